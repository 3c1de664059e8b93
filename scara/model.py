"""The Pinocchio model: the URDF generated from the parameter file, loaded once.

:class:`Robot` is a thin wrapper: it owns a ``pinocchio.Model`` and its ``Data``,
checks inputs (shape, finiteness) and returns plain numpy arrays in SI. The raw
objects stay reachable as ``robot.model`` and ``robot.data`` for anything it does not
wrap.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin

from scara.errors import InputError, JointLimitError, ParameterError
from scara.kinematics import as_finite
from scara.params import RobotParams, default_params
from scara.urdf import generate_urdf


class Robot:
    """Pinocchio model of a robot described by a parameter file.

    Args:
        params: The robot; None for the report's SCARA (the packaged parameter file).
        urdf_path: Load this URDF instead of generating one from ``params`` (its joints
            must match the parameter file's moving joints, in order).

    Attributes:
        params: The parameters (SI).
        model: The ``pinocchio.Model``.
        data: Its ``pinocchio.Data``, reused by every call (not thread-safe).
        tool_frame_id: Pinocchio frame index of the tool frame (``tool0``).

    Raises:
        ParameterError: The URDF does not load or does not match the parameters.
    """

    def __init__(self, params: RobotParams | None = None,
                 urdf_path: str | Path | None = None) -> None:
        self.params = params or default_params()
        try:
            if urdf_path is None:
                self.model = pin.buildModelFromXML(generate_urdf(self.params))
            else:
                self.model = pin.buildModelFromUrdf(str(urdf_path))
        except (RuntimeError, ValueError) as e:
            raise ParameterError(str(urdf_path or self.params.path), "",
                                 f"Pinocchio cannot load the URDF ({e})") from e
        names = [self.model.names[i] for i in range(1, self.model.njoints)]
        expected = [j.name for j in self.params.moving_joints]
        if names != expected or self.model.nq != self.params.nq:
            raise ParameterError(str(urdf_path or self.params.path), "joint",
                                 f"URDF joints {names} do not match the parameter file's "
                                 f"{expected}")
        self.model.gravity.linear = np.array(self.params.gravity)
        self.data = self.model.createData()
        if not self.model.existFrame(self.params.tool_frame):
            raise ParameterError(str(urdf_path or self.params.path), "robot.tool_frame",
                                 f"no frame {self.params.tool_frame!r} in the URDF")
        self.tool_frame_id = self.model.getFrameId(self.params.tool_frame)

    @property
    def nq(self) -> int:
        """Number of joint coordinates (4 for the SCARA)."""
        return int(self.model.nq)

    @property
    def link_names(self) -> list[str]:
        """Names of the links (base first), then the tool frame."""
        return [link.name for link in self.params.links] + [self.params.tool_frame]

    def check_q(self, q: object, name: str = "q") -> np.ndarray:
        """Return ``q`` as a float (nq,) array.

        Raises:
            InputError: Wrong shape or not finite.
        """
        array = as_finite(name, q, (self.nq,))
        if array.shape != (self.nq,):
            raise InputError(name, f"must have shape ({self.nq},), got {array.shape}")
        return array

    def limit_violations(self, q: object) -> list[JointLimitError]:
        """The joint-limit violations of a configuration, as (unraised) errors.

        Args:
            q: (nq,) joint values [rad, m].

        Returns:
            One :class:`JointLimitError` per joint outside its limits, in joint order.
        """
        q = self.check_q(q)
        return [JointLimitError(j.name, float(v), j.lower, j.upper, j.unit)
                for j, v in zip(self.params.moving_joints, q, strict=True)
                if not j.lower <= v <= j.upper]

    def tool_pose(self, q: object) -> np.ndarray:
        """Pose of the tool frame in the base frame, by Pinocchio.

        Args:
            q: (nq,) joint values [rad, m], or (N, nq) for a loop over N configurations.

        Returns:
            (4, 4) T_base_tool [m], or (N, 4, 4).

        Raises:
            InputError: Wrong shape or not finite.
        """
        return self.frame_pose(q, self.params.tool_frame)

    def frame_pose(self, q: object, frame: str) -> np.ndarray:
        """Pose of a named frame (a link or the tool) in the base frame.

        Args:
            q: (nq,) joint values [rad, m], or (N, nq).
            frame: Frame name, e.g. ``"link2"`` or ``"tool0"``.

        Returns:
            (4, 4) T_base_frame [m], or (N, 4, 4).

        Raises:
            InputError: Wrong shape, not finite, or no such frame.
        """
        if not self.model.existFrame(frame):
            raise InputError("frame", f"no frame {frame!r} (frames: {', '.join(self.link_names)})")
        frame_id = self.model.getFrameId(frame)
        qs = as_finite("q", q, (self.nq,))
        flat = qs.reshape(-1, self.nq)
        out = np.empty((flat.shape[0], 4, 4))
        for k, qk in enumerate(flat):
            pin.forwardKinematics(self.model, self.data, qk)
            out[k] = pin.updateFramePlacement(self.model, self.data, frame_id).homogeneous
        return out.reshape(*qs.shape[:-1], 4, 4)

    def frame_poses(self, q: object) -> dict[str, np.ndarray]:
        """Poses of every link frame and of the tool frame in the base frame.

        Args:
            q: (nq,) joint values [rad, m].

        Returns:
            Frame name -> (4, 4) T_base_frame [m], base first, tool last.
        """
        q = self.check_q(q)
        pin.framesForwardKinematics(self.model, self.data, q)
        return {name: self.data.oMf[self.model.getFrameId(name)].homogeneous.copy()
                for name in self.link_names}
