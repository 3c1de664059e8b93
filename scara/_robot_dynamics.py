"""The dynamics methods of :class:`scara.model.Robot`: Pinocchio's rigid-body algorithms.

SI in and out. Every method takes one configuration, (nq,), or a batch, (..., nq),
which it loops over (Pinocchio's calls take about a microsecond each). Units of a
joint-space quantity follow the joint: torques [N m] for revolute joints and forces
[N] for prismatic ones; M is [kg m^2] between two revolute joints, [kg m] between a
revolute and a prismatic one and [kg] between two prismatic ones. Each computes in
the calling thread's Pinocchio ``Data`` (see :class:`scara.model.Robot`). A Robot
built with ``drives=True`` has the drives' armature in its Pinocchio model and adds
their joint friction tau_f(dq) where velocities enter: inverse dynamics
(M ddq + C dq + G + tau_f), the nonlinear effects (C dq + G + tau_f) and forward
dynamics (ABA of tau - tau_f).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, cast

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from scara._arrays import as_float_array
from scara.checks import float64_arrays4 as _float64_arrays4
from scara.checks import float64_vectors4 as _float64_vectors4
from scara.drives.drivetrain import Drives
from scara.errors import InputError

_rnea = pin.rnea
_ndarray = np.ndarray
_FLOAT64 = np.dtype(np.float64)
_SHAPE4 = (4,)
_isfinite = math.isfinite
_crba = pin.crba
_aba = pin.aba


class RobotDynamics:
    """Mixin of :class:`scara.model.Robot` (its ``model``, ``nq`` and per-thread Data)."""

    model: pin.Model
    drives: Drives | None
    _local: Any
    _single: tuple[pin.Model, pin.Data | None, int]

    @property
    def nq(self) -> int:
        """Number of joint coordinates (4 for the SCARA)."""
        return int(self.model.nq)

    @property
    def data(self) -> pin.Data:
        """The calling thread's ``pinocchio.Data`` (each thread has its own)."""
        return self._local.data

    def inverse_dynamics(
        self,
        q: ArrayLike,
        dq: ArrayLike,
        ddq: ArrayLike,
        check: bool = True,
        friction: bool = True,
    ) -> np.ndarray:
        """Joint torques that produce an acceleration, by Pinocchio's RNEA.

        tau = M(q) ddq + C(q, dq) dq + G(q), gravity from the parameter file; with drives
        M includes the armature and tau the friction tau_f(dq).

        Args:
            q: (..., nq) joint values [rad, m].
            dq: (..., nq) joint velocities [rad/s, m/s].
            ddq: (..., nq) joint accelerations [rad/s^2, m/s^2].
            check: False skips every input check for speed in a hot loop: q, dq, ddq
                must then be finite float64 (nq,) arrays (anything else is Pinocchio's
                error or garbage).
            friction: False leaves the drives' friction out (the armature stays): the
                part of tau that is quadratic in the path speed, for the planner.

        Returns:
            (..., nq) tau [N m for revolute joints, N for prismatic ones].

        Raises:
            InputError: Not real numbers, wrong shape, batch shapes that differ, not
                finite, or so large that tau is not finite.

        The fast path (three float64 (nq,) arrays) checks only tau finite: a NaN or an
        infinity in any input makes tau not finite (see
        :func:`scara.checks.float64_arrays4`), and so do finite inputs that overflow
        (dq = 1e200); the general path then says which input.
        """
        model, data, _ = self._single  # (one call: the single-call Data)
        if (
            not check
            # float64_arrays4's test written out for the common case (numpy's own float64
            # dtype object), which spares a call; the function decides the rest
            or (
                type(q) is _ndarray
                and type(dq) is _ndarray
                and type(ddq) is _ndarray
                and q.dtype is _FLOAT64
                and dq.dtype is _FLOAT64
                and ddq.dtype is _FLOAT64
                and q.shape == dq.shape == ddq.shape == _SHAPE4
            )
            or _float64_arrays4(q, dq, ddq)
        ):  # the fast path (see Robot)
            try:
                tau = _rnea(model, data or self._local.data, q, dq, ddq)
                if friction and self.drives is not None:
                    tau = tau + self.drives.friction_torque(dq)
                if not check:
                    return tau
                # a finite sum proves every entry finite (see float64_vectors4), and so
                # every input; one that is not goes to the general path, which says why
                t0, t1, t2, t3 = tau.tolist()
                if _isfinite(t0 + t1 + t2 + t3):
                    return tau
            except (TypeError, ValueError):  # check=False and not (4,) float arrays
                pass
        return self._each(
            lambda data, a, b, c: (
                pin.rnea(self.model, data, a, b, c) + (self._friction(b) if friction else 0.0)
            ),
            (self.nq,),
            ("q", q),
            ("dq", dq),
            ("ddq", ddq),
        )

    def _friction(self, dq: np.ndarray) -> np.ndarray | float:
        """The drives' joint friction at (nq,) dq [N m, N]; 0.0 for the rigid body."""
        return 0.0 if self.drives is None else self.drives.friction_torque(dq)

    def mass_matrix(self, q: ArrayLike, check: bool = True) -> np.ndarray:
        """Joint-space inertia matrix M(q), by Pinocchio's CRBA (+ the armature with drives).

        The C++ CRBA fills only the upper triangle of ``data.M``; Pinocchio's Python
        ``crba`` copies it into the lower one and returns the full symmetric M (the
        test suite checks that it is exactly symmetric, so a change would be caught).

        Args:
            q: (..., nq) joint values [rad, m].
            check: False skips every input check for speed in a hot loop: q must
                then be a finite float64 (nq,) array (anything else is Pinocchio's
                error or garbage).

        Returns:
            (..., nq, nq) M [kg m^2 revolute-revolute, kg m revolute-prismatic, kg
            prismatic-prismatic].

        Raises:
            InputError: Wrong shape or not finite.
        """
        if not check or _float64_vectors4(q):  # the fast path, as in Robot.tool_pose
            model, data, _ = self._single  # (one call: the single-call Data)
            try:
                return _crba(model, data or self._local.data, q)
            except (TypeError, ValueError):  # check=False and not a (4,) float array
                pass
        return self._each(
            lambda data, a: pin.crba(self.model, data, a), (self.nq, self.nq), ("q", q)
        )

    def coriolis_matrix(self, q: ArrayLike, dq: ArrayLike) -> np.ndarray:
        """Coriolis and centrifugal matrix C(q, dq), by Pinocchio.

        C dq is the velocity term of the equations of motion, and dM/dt - 2 C is
        skew-symmetric (Pinocchio's ``computeCoriolisMatrix``).

        Args:
            q: (..., nq) joint values [rad, m].
            dq: (..., nq) joint velocities [rad/s, m/s].

        Returns:
            (..., nq, nq) C [the units of M per second].

        Raises:
            InputError: Wrong shape, batch shapes that differ, or not finite.
        """
        return self._each(
            lambda data, a, b: pin.computeCoriolisMatrix(self.model, data, a, b),
            (self.nq, self.nq),
            ("q", q),
            ("dq", dq),
        )

    def gravity_torque(self, q: ArrayLike) -> np.ndarray:
        """Generalised gravity G(q): the torques that hold the arm still, by Pinocchio.

        Args:
            q: (..., nq) joint values [rad, m].

        Returns:
            (..., nq) G [N m, N].

        Raises:
            InputError: Wrong shape or not finite.
        """
        return self._each(
            lambda data, a: pin.computeGeneralizedGravity(self.model, data, a),
            (self.nq,),
            ("q", q),
        )

    def nonlinear_effects(self, q: ArrayLike, dq: ArrayLike) -> np.ndarray:
        """C(q, dq) dq + G(q), by Pinocchio (+ the drives' friction with drives).

        Args:
            q: (..., nq) joint values [rad, m].
            dq: (..., nq) joint velocities [rad/s, m/s].

        Returns:
            (..., nq) [N m, N].

        Raises:
            InputError: Wrong shape, batch shapes that differ, or not finite.
        """
        return self._each(
            lambda data, a, b: pin.nonLinearEffects(self.model, data, a, b) + self._friction(b),
            (self.nq,),
            ("q", q),
            ("dq", dq),
        )

    def forward_dynamics(self, q: ArrayLike, dq: ArrayLike, tau: ArrayLike) -> np.ndarray:
        """Joint accelerations under given torques, by Pinocchio's ABA.

        With drives: M + diag(armature) in ABA, and the torque that accelerates is
        tau - tau_f(dq). Joint limits are not modelled: the arm moves freely through them.

        Args:
            q: (..., nq) joint values [rad, m].
            dq: (..., nq) joint velocities [rad/s, m/s].
            tau: (..., nq) joint torques [N m, N].

        Returns:
            (..., nq) ddq [rad/s^2, m/s^2].

        Raises:
            InputError: Wrong shape, batch shapes that differ, or not finite.

        The fast path (three float64 (nq,) arrays, as a simulation's integrator passes
        them) checks only ddq finite, as :meth:`inverse_dynamics` does with tau: ABA's
        every acceleration depends on the inputs through products, sums and the joint
        inertias' divisions, with no branch on the values, so a NaN or an infinity in
        any input leaves some ddq not finite (the suite checks it for every entry); the
        general path then says which input.
        """
        if _float64_arrays4(q, dq, tau):  # the fast path (see Robot)
            model, data, _ = self._single  # (one call: the single-call Data)
            drives = self.drives
            try:
                ddq = _aba(
                    model,
                    data or self._local.data,
                    q,
                    dq,
                    tau if drives is None else cast(np.ndarray, tau) - drives.friction_torque(dq),
                )
                a0, a1, a2, a3 = ddq.tolist()
                if _isfinite(a0 + a1 + a2 + a3):
                    return ddq
            except (TypeError, ValueError):
                pass
        return self._each(
            lambda data, a, b, c: pin.aba(self.model, data, a, b, c - self._friction(b)),
            (self.nq,),
            ("q", q),
            ("dq", dq),
            ("tau", tau),
        )

    def base_wrench(self, q: ArrayLike, dq: ArrayLike, ddq: ArrayLike) -> np.ndarray:
        """The wrench the base exerts on the arm through the first joint, by RNEA.

        Pinocchio's ``data.f[1]`` (the spatial force joint 1 transmits, in joint 1's
        frame) moved to the base frame; gravity included. The arm pushes on the base
        with the opposite wrench. (Pinocchio merges links fixed to the base into it: for
        a table whose first rows are fixed this is the wrench through the first moving
        joint, while :mod:`scara.dynamics.newton_euler` reports row 1's.)

        Args:
            q: (..., nq) joint values [rad, m].
            dq: (..., nq) joint velocities [rad/s, m/s].
            ddq: (..., nq) joint accelerations [rad/s^2, m/s^2].

        Returns:
            (..., 6) (force [N], moment about the base origin [N m]), base axes.

        Raises:
            InputError: Wrong shape, batch shapes that differ, or not finite.
        """

        def wrench(data: pin.Data, a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
            pin.rnea(self.model, data, a, b, c)
            # Joint 1 hangs off the universe: its placement liMi[1] is oMi[1] (which
            # RNEA does not update).
            return data.liMi[1].act(data.f[1]).vector

        return self._each(wrench, (6,), ("q", q), ("dq", dq), ("ddq", ddq))

    def kinetic_energy(self, q: ArrayLike, dq: ArrayLike) -> np.ndarray:
        """Kinetic energy of the arm, by Pinocchio (the rotors' too, with drives).

        Args:
            q: (..., nq) joint values [rad, m].
            dq: (..., nq) joint velocities [rad/s, m/s].

        Returns:
            (...) kinetic energy [J].
        """
        return self._each(
            lambda data, a, b: np.array(pin.computeKineticEnergy(self.model, data, a, b)),
            (),
            ("q", q),
            ("dq", dq),
        )

    def potential_energy(self, q: ArrayLike) -> np.ndarray:
        """Gravitational potential energy, -sum_i m_i g . c_i, zero at the base origin.

        Args:
            q: (..., nq) joint values [rad, m].

        Returns:
            (...) potential energy [J].
        """
        return self._each(
            lambda data, a: np.array(pin.computePotentialEnergy(self.model, data, a)),
            (),
            ("q", q),
        )

    def _each(
        self,
        fn: Callable[..., np.ndarray],
        out_shape: tuple[int, ...],
        *named: tuple[str, ArrayLike],
    ) -> np.ndarray:
        """Apply ``fn(data, ...)`` to each configuration of one or more (..., nq) inputs.

        Raises:
            InputError: An input is not real numbers, has the wrong trailing shape or is
                not finite, the inputs' batch shapes differ, or the result is not finite.
        """
        arrays = [as_float_array(name, value, (self.nq,)) for name, value in named]
        batch = arrays[0].shape[:-1]
        for (name, _), array in zip(named, arrays, strict=True):
            if array.shape[:-1] != batch:
                raise InputError(
                    name, f"batch shape {array.shape[:-1]} differs from {named[0][0]}'s {batch}"
                )
        flat = [a.reshape(-1, self.nq) for a in arrays]
        out = np.empty((flat[0].shape[0], *out_shape))
        data = self.data
        for k in range(out.shape[0]):
            out[k] = fn(data, *(a[k] for a in flat))
        if not np.isfinite(out).all():
            k = int(np.flatnonzero(~np.isfinite(out.reshape(len(out), -1)).all(axis=1))[0])
            names = ", ".join(name for name, _ in named)
            raise InputError(names, f"too large: the result of configuration {k} is not finite")
        return out.reshape((*batch, *out_shape))
