"""The Pinocchio model: the URDF generated from the parameter file, loaded once.

:class:`Robot` is a thin wrapper: it owns a ``pinocchio.Model`` and one ``Data`` per
thread, checks inputs (type, shape, finiteness) and returns plain numpy arrays in SI.
The raw objects stay reachable as ``robot.model`` and ``robot.data`` for anything it
does not wrap.
"""

from __future__ import annotations

import sys
import threading
from functools import cached_property, lru_cache
from pathlib import Path

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from scara._arrays import as_float_array
from scara._robot_dynamics import RobotDynamics
from scara.checks import float64_vectors4 as _float64_vectors4
from scara.errors import InputError, JointLimitError, ParameterError
from scara.kinematics.closed_form import ScaraGeometry, scara_geometry
from scara.params import RobotParams, default_params
from scara.urdf import generate_urdf

#: ``frame`` names of :meth:`Robot.jacobian`: the axes the twist is written in, with
#: Pinocchio's reference frame and the rows kept ("task": x, y, z, yaw of the base one).
JACOBIAN_FRAMES: dict[str, tuple[pin.ReferenceFrame, tuple[int, ...] | None]] = {
    "base": (pin.LOCAL_WORLD_ALIGNED, None),  # base axes, at the frame's origin (J_base)
    "tool": (pin.LOCAL, None),  # the frame's own axes (J_tool for the tool frame)
    "task": (pin.LOCAL_WORLD_ALIGNED, (0, 1, 2, 5)),  # rows x, y, z, yaw of J_base
}
#: The names before ``frame``: ``reference="world_aligned" | "local"``, still accepted.
_REFERENCES = {"world_aligned": "base", "local": "tool"}

#: Whether one Pinocchio call runs to its end before another Python thread runs. In a
#: CPython with the GIL it does: a C++ call that never releases the GIL (Pinocchio's
#: bindings do not; the test suite checks that threads sharing a Data through such calls
#: get the serial results) is atomic for the other Python threads. A free-threaded
#: CPython has no such lock, and every call then computes in the per-thread Data.
CALLS_ARE_ATOMIC: bool = getattr(sys, "_is_gil_enabled", lambda: True)()

# Module-level names for the hot paths (a global lookup instead of two attribute ones).
_frames_forward_kinematics = pin.framesForwardKinematics
_compute_frame_jacobian = pin.computeFrameJacobian
_LOCAL_WORLD_ALIGNED = pin.LOCAL_WORLD_ALIGNED


class _ThreadData(threading.local):
    """A ``pinocchio.Data`` of the model for each thread (``.data``), made on first use.

    ``.fk`` is the pair of that Data and a live view of its tool-frame pose
    (``data.oMf``), for code that reads the pose after a call that updates it.

    (``threading.local`` calls ``__init__`` again, with the same arguments, in every
    thread that touches the object.)
    """

    def __init__(self, model: pin.Model, tool_frame_id: int) -> None:
        self.data = model.createData()
        self.fk = (self.data, self.data.oMf[tool_frame_id])


class Robot(RobotDynamics):
    """Pinocchio model of a robot described by a parameter file.

    **Threads.** A Robot may be shared by threads: every method computes in the calling
    thread's own ``pinocchio.Data`` (created on its first call there), or, where it is
    one Pinocchio call that returns a new array (the fast paths of the Jacobian, RNEA,
    CRBA and ABA), in a Data that only such calls use, which the GIL serialises (see
    :data:`CALLS_ARE_ATOMIC`); the model is only read, so concurrent calls give the
    results of serial ones. The arrays a method returns are new ones, never views of
    the Data. What is not safe: changing ``robot.model`` (e.g. its gravity) while
    another thread computes, and sharing one thread's ``robot.data`` with another.

    The dynamics methods (RNEA, CRBA, ABA, ...) come from
    :class:`scara._robot_dynamics.RobotDynamics`.

    **Inputs.** Joint arguments are checked (real numbers of the right shape, finite:
    float64, float32, integers and lists are accepted; complex numbers, strings,
    booleans and ragged nesting are refused with an :class:`~scara.errors.InputError`).
    A native-endian float64 (4,) array of finite values takes a fast path, tested by
    :func:`scara.checks.float64_vectors4` (a few attribute reads and one sum of the
    values, ~0.2 us an array against Pinocchio's ~0.5-1 us call). Other byte orders
    (which Pinocchio would read as garbage), other dtypes, subclasses and other shapes
    take the general path; ``check=False`` (FK, Jacobian, RNEA, CRBA) skips even the
    fast test.

    **Drives.** ``drives=True`` adds the parameter file's drives (``[[drive]]``): their
    reflected inertia G^2 (J_motor + J_input) as Pinocchio's ``model.armature`` (in
    RNEA, CRBA, ABA and the kinetic energy), and their friction
    (:meth:`scara.drives.drivetrain.Drives.friction_torque`, one smooth sign) in
    :meth:`inverse_dynamics`, :meth:`nonlinear_effects` and :meth:`forward_dynamics`.
    The default is the rigid-body arm of the report (its M11, M33 and G).

    Args:
        params: The robot; None for the report's SCARA (the packaged parameter file).
        urdf_path: Load this URDF instead of generating one from ``params`` (its joints
            must match the parameter file's moving joints, in order).
        drives: Include the drives (above); False for the rigid body.

    Attributes:
        params: The parameters (SI).
        model: The ``pinocchio.Model`` (shared by every thread, read only).
        tool_frame_id: Pinocchio frame index of the tool frame (``tool0``).
        drives: The drives included, or None (the rigid body).

    Raises:
        ParameterError: The URDF does not load or does not match the parameters, or
            ``drives`` is asked of a file without drives.
    """

    def __init__(
        self,
        params: RobotParams | None = None,
        urdf_path: str | Path | None = None,
        drives: bool = False,
    ) -> None:
        self.params = params or default_params()
        self.drives = None
        if drives:
            if self.params.drives is None:
                raise ParameterError(
                    self.params.path, "drive", "the parameter file has no drives ([[drive]] tables)"
                )
            self.drives = self.params.drives
        try:
            if urdf_path is None:
                self.model = pin.buildModelFromXML(generate_urdf(self.params))
            else:
                self.model = pin.buildModelFromUrdf(str(urdf_path))
        except (RuntimeError, ValueError) as e:
            raise ParameterError(
                str(urdf_path or self.params.path), "", f"Pinocchio cannot load the URDF ({e})"
            ) from e
        names = [self.model.names[i] for i in range(1, self.model.njoints)]
        expected = [j.name for j in self.params.moving_joints]
        if names != expected or self.model.nq != self.params.nq:
            raise ParameterError(
                str(urdf_path or self.params.path),
                "joint",
                f"URDF joints {names} do not match the parameter file's {expected}",
            )
        self.model.gravity.linear = np.array(self.params.gravity)
        if self.drives is not None:
            self.model.armature = np.array(self.drives.armature)
        if not self.model.existFrame(self.params.tool_frame):
            raise ParameterError(
                str(urdf_path or self.params.path),
                "robot.tool_frame",
                f"no frame {self.params.tool_frame!r} in the URDF",
            )
        self.tool_frame_id = self.model.getFrameId(self.params.tool_frame)
        self._q_shape = (int(self.model.nq),)
        self._local = _ThreadData(self.model, self.tool_frame_id)
        #: (model, the Data of single Pinocchio calls or None for the per-thread one,
        #: tool frame id): one attribute lookup on the fast paths.
        self._single = (
            self.model,
            self.model.createData() if CALLS_ARE_ATOMIC else None,
            self.tool_frame_id,
        )

    @cached_property
    def geometry(self) -> ScaraGeometry:
        """The closed forms' lengths and limits of this robot (computed once).

        Raises:
            ParameterError: The robot is not a 3RP SCARA.
        """
        return scara_geometry(self.params)

    @property
    def link_names(self) -> list[str]:
        """Names of the links (base first), then the tool frame."""
        return [link.name for link in self.params.links] + [self.params.tool_frame]

    def check_q(self, q: object, name: str = "q") -> NDArray[np.float64]:
        """Return ``q`` as a float (nq,) array.

        Raises:
            InputError: Not real numbers, wrong shape or not finite.
        """
        array = as_float_array(name, q, (self.nq,))
        if array.shape != (self.nq,):
            raise InputError(name, f"must have shape ({self.nq},), got {array.shape}")
        return array

    def limit_violations(self, q: ArrayLike) -> list[JointLimitError]:
        """The joint-limit violations of a configuration, as (unraised) errors.

        Args:
            q: (nq,) joint values [rad, m].

        Returns:
            One :class:`JointLimitError` per joint outside its limits, in joint order.
        """
        from scara.checks import limit_violations

        return limit_violations(self.params, self.check_q(q))

    def tool_pose(self, q: ArrayLike, check: bool = True) -> NDArray[np.float64]:
        """Pose of the tool frame in the base frame, by Pinocchio.

        Args:
            q: (nq,) joint values [rad, m], or (N, nq) for a loop over N configurations.
            check: False skips every input check for speed in a hot loop: q must
                then be a finite float64 (nq,) array (anything else is Pinocchio's
                error or garbage).

        Returns:
            (4, 4) T_base_tool [m], or (N, 4, 4).

        Raises:
            InputError: Not real numbers, wrong shape or not finite.
        """
        # The fast path (see the class docstring): one call, then the live view of the
        # per-thread Data's tool pose. (4: the SCARA's joints; another nq takes the
        # general path.)
        if not check or _float64_vectors4(q):
            data, placement = self._local.fk
            try:
                _frames_forward_kinematics(self.model, data, q)
                return placement.homogeneous
            except (TypeError, ValueError):  # check=False and not a (4,) float array
                pass
        return self.frame_pose(q, self.params.tool_frame)

    def frame_pose(self, q: ArrayLike, frame: str) -> NDArray[np.float64]:
        """Pose of a named frame (a link or the tool) in the base frame.

        Args:
            q: (nq,) joint values [rad, m], or (N, nq).
            frame: Frame name, e.g. ``"link2"`` or ``"tool0"``.

        Returns:
            (4, 4) T_base_frame [m], or (N, 4, 4).

        Raises:
            InputError: Not real numbers, wrong shape, not finite, or no such frame.
        """
        frame_id = self._frame_id(frame)
        qs = as_float_array("q", q, (self.nq,))
        flat = qs.reshape(-1, self.nq)
        out = np.empty((flat.shape[0], 4, 4))
        data = self.data
        for k, qk in enumerate(flat):
            pin.forwardKinematics(self.model, data, qk)
            out[k] = pin.updateFramePlacement(self.model, data, frame_id).homogeneous
        return out.reshape(*qs.shape[:-1], 4, 4)

    # -------------------------------------------------------------- Jacobians

    def _frame_id(self, frame: str | None) -> int:
        """Pinocchio index of a named frame; None for the tool frame."""
        if frame is None:
            return int(self.tool_frame_id)
        if not isinstance(frame, str) or not self.model.existFrame(frame):
            raise InputError("frame", f"no frame {frame!r} (frames: {', '.join(self.link_names)})")
        return int(self.model.getFrameId(frame))

    @staticmethod
    def _axes(
        frame: str, reference: str | None
    ) -> tuple[pin.ReferenceFrame, tuple[int, ...] | None]:
        """Pinocchio's reference frame and the rows kept for a ``frame`` name."""
        if reference is not None:  # the name before ``frame``
            if reference not in _REFERENCES:
                raise InputError(
                    "reference", f"must be one of {', '.join(_REFERENCES)}, got {reference!r}"
                )
            frame = _REFERENCES[reference]
        try:
            return JACOBIAN_FRAMES[_REFERENCES.get(frame, frame)]
        except (KeyError, TypeError):
            raise InputError(
                "frame", f"must be one of {', '.join(JACOBIAN_FRAMES)}, got {frame!r}"
            ) from None

    def jacobian(
        self,
        q: ArrayLike,
        frame: str = "base",
        at: str | None = None,
        check: bool = True,
        reference: str | None = None,
    ) -> NDArray[np.float64]:
        """Frame Jacobian by Pinocchio (``computeFrameJacobian``).

        (``at``, ``check`` and ``reference`` are not keyword-only: a keyword-only
        default costs a dictionary lookup per call, a sixth of the check's budget.)

        Args:
            q: (nq,) joint values [rad, m], or (..., nq) for a loop over configurations.
            frame: The axes of the twist: ``"base"``: the twist of the frame's origin in
                base axes (LOCAL_WORLD_ALIGNED; J_base, the report's ^0J); ``"tool"``:
                the same twist in the frame's own axes (LOCAL; J_tool for the tool);
                ``"task"``: rows x, y, z, yaw of the base one.
            at: The frame whose origin moves (a link or the tool); None for the tool
                frame (``tool0``).
            check: False skips every input check for speed in a hot loop: q must
                then be a finite float64 (nq,) array (anything else is Pinocchio's
                error or garbage).
            reference: The older name of ``frame``: ``"world_aligned"`` (= ``"base"``)
                or ``"local"`` (= ``"tool"``); ``frame`` also accepts these two.

        Returns:
            (6, nq) J (rows v [m/s], omega [rad/s]) per unit joint rate, or (4, nq)
            for ``"task"``; (..., 6 or 4, nq) for a batch.

        Raises:
            InputError: Not real numbers, wrong shape, not finite, unknown frame.
        """
        if at is None and reference is None and frame == "base":
            if not check or _float64_vectors4(q):  # the fast path, as in tool_pose
                model, data, frame_id = self._single  # (one call: the single-call Data)
                try:
                    return _compute_frame_jacobian(
                        model, data or self._local.data, q, frame_id, _LOCAL_WORLD_ALIGNED
                    )
                except (TypeError, ValueError):  # check=False and not a (4,) float array
                    pass
        rf, rows = self._axes(frame, reference)
        frame_id = self._frame_id(at)
        qs = as_float_array("q", q, (self.nq,))
        flat = qs.reshape(-1, self.nq)
        out = np.empty((flat.shape[0], 6, self.nq))
        data = self.data
        for k, qk in enumerate(flat):
            out[k] = pin.computeFrameJacobian(self.model, data, qk, frame_id, rf)
        out = out if rows is None else out[:, rows]
        return out.reshape(*qs.shape[:-1], *out.shape[1:])

    def jacobian_time_variation(
        self,
        q: ArrayLike,
        dq: ArrayLike,
        frame: str = "base",
        *,
        at: str | None = None,
        reference: str | None = None,
    ) -> NDArray[np.float64]:
        """Time derivative dJ/dt of a frame Jacobian, by Pinocchio.

        Pinocchio's ``computeJointJacobiansTimeVariation`` and
        ``getFrameJacobianTimeVariation``. For Pinocchio 4.1, and every ``frame``,
        this is the time derivative of :meth:`jacobian` with the same ``frame``
        along ``dq`` (the test suite checks it by central differences of
        :meth:`jacobian`, so a change of Pinocchio's convention would fail there).

        Args:
            q: (nq,) joint values [rad, m], or (..., nq).
            dq: Joint velocities [rad/s, m/s], the shape of ``q``.
            frame: ``"base"``, ``"tool"`` or ``"task"``, as for :meth:`jacobian`.
            at: Frame name; None for the tool frame.
            reference: The older name of ``frame``, as for :meth:`jacobian`.

        Returns:
            (6, nq) dJ/dt ((4, nq) for ``"task"``), or (..., 6 or 4, nq).

        Raises:
            InputError: Not real numbers, wrong shapes, not finite, unknown frame.
        """
        rf, rows = self._axes(frame, reference)
        frame_id = self._frame_id(at)
        qs = as_float_array("q", q, (self.nq,))
        dqs = as_float_array("dq", dq, (self.nq,))
        if dqs.shape != qs.shape:
            raise InputError("dq", f"must have the shape of q {qs.shape}, got {dqs.shape}")
        flat, dflat = qs.reshape(-1, self.nq), dqs.reshape(-1, self.nq)
        out = np.empty((flat.shape[0], 6, self.nq))
        data = self.data
        for k, (qk, dqk) in enumerate(zip(flat, dflat, strict=True)):
            pin.computeJointJacobiansTimeVariation(self.model, data, qk, dqk)
            pin.updateFramePlacement(self.model, data, frame_id)
            out[k] = pin.getFrameJacobianTimeVariation(self.model, data, frame_id, rf)
        out = out if rows is None else out[:, rows]
        return out.reshape(*qs.shape[:-1], *out.shape[1:])

    def frame_poses(self, q: ArrayLike) -> dict[str, NDArray[np.float64]]:
        """Poses of every link frame and of the tool frame in the base frame.

        Args:
            q: (nq,) joint values [rad, m].

        Returns:
            Frame name -> (4, 4) T_base_frame [m], base first, tool last.
        """
        q = self.check_q(q)
        data = self.data
        pin.framesForwardKinematics(self.model, data, q)
        return {
            name: data.oMf[self.model.getFrameId(name)].homogeneous.copy()
            for name in self.link_names
        }


@lru_cache(maxsize=16)
def planning_robot(params: RobotParams) -> Robot:
    """The Robot that motion is planned, simulated and reported with.

    Its drives (armature and friction) are included when the parameter file has them:
    the torques the planner bounds are the joint torques the drives must give. Built
    once for equal parameters (a Robot is immutable; its scratch Data is per thread):
    a map plans hundreds of cycles of one robot.

    Args:
        params: The robot (its payload included).
    """
    return Robot(params, drives=params.drives is not None)
