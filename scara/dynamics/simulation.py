"""Forward simulation: the equations of motion integrated with classical Runge-Kutta.

The accelerations come from Pinocchio's ABA (:meth:`scara.model.Robot.forward_dynamics`).
Joint limits are not modelled: the arm moves freely through them (a free fall of joint
4 leaves its 302 mm stroke after about 0.2 s). That is what the energy check wants --
a conservative system, no contact forces -- and it is said wherever a result depends
on it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from scara.checks import MAX_SAMPLES, as_finite, check_derived_count, float64_vectors4
from scara.errors import InputError

if TYPE_CHECKING:
    from scara.model import Robot

Array = NDArray[np.float64]

#: Largest accepted step [s]: 1 ms keeps the energy drift of RK4 below 1e-6 relative.
MAX_STEP = 1e-3


@dataclass(frozen=True)
class Simulation:
    """A simulated motion, sampled at every step.

    Attributes:
        t: (n_steps + 1,) times [s], from 0.
        q: (n_steps + 1, nq) joint values [rad, m].
        dq: (n_steps + 1, nq) joint velocities [rad/s, m/s].
    """

    t: Array
    q: Array
    dq: Array


def simulate(
    robot: Robot,
    q0: ArrayLike,
    dq0: ArrayLike,
    duration: float,
    step: float = MAX_STEP,
    torque: Callable[[float, Array, Array], ArrayLike] | None = None,
) -> Simulation:
    """Integrate M(q) ddq + C(q, dq) dq + G(q) = tau with RK4 and ABA.

    Args:
        robot: The Pinocchio model.
        q0: (nq,) initial joint values [rad, m].
        dq0: (nq,) initial joint velocities [rad/s, m/s].
        duration: Length of the motion [s]; rounded to a whole number of steps, at
            most :data:`scara.checks.MAX_SAMPLES` of them (every state is kept).
        step: Integration step [s], at most :data:`MAX_STEP`.
        torque: tau(t [s], q, dq) -> (nq,) [N m, N]; None for zero torque (free motion).

    Returns:
        The states at every step.

    Raises:
        InputError: A state has the wrong shape or is not finite, or the step or the
            duration is not positive, or the step is above :data:`MAX_STEP`.
        CountError: duration / step is more than MAX_SAMPLES steps.
    """
    q = robot.check_q(q0, "q0")
    dq = robot.check_q(dq0, "dq0")
    if not 0.0 < step <= MAX_STEP:
        raise InputError("step", f"must lie in (0, {MAX_STEP:g}] s, got {step!r}")
    if not (np.isfinite(duration) and duration > 0.0):
        raise InputError("duration", f"must be a positive number of seconds, got {duration!r}")
    steps = duration / step
    detail = f"a duration of {duration:g} s in steps of {step:g} s"
    check_derived_count("steps", steps, MAX_SAMPLES, detail)
    n_steps = max(1, round(steps))
    zero = np.zeros(robot.nq)

    def tau(t: float, qk: Array, dqk: Array) -> Array:
        if torque is None:
            return zero
        value = torque(t, qk, dqk)
        # a finite float64 (4,) array as it is (the common case, checked cheaply); any
        # other answer is converted or refused with the facts
        if float64_vectors4(value):
            return cast(Array, value)
        return as_finite("torque", value, (robot.nq,))

    def accel(t: float, qk: Array, dqk: Array) -> Array:
        return robot.forward_dynamics(qk, dqk, tau(t, qk, dqk))

    ts = np.asarray(np.arange(n_steps + 1) * step, dtype=np.float64)
    qs = np.empty((n_steps + 1, robot.nq))
    dqs = np.empty((n_steps + 1, robot.nq))
    qs[0], dqs[0] = q, dq
    for k in range(n_steps):
        t = ts[k]
        k1q, k1v = dq, accel(t, q, dq)
        k2q, k2v = (
            dq + 0.5 * step * k1v,
            accel(t + 0.5 * step, q + 0.5 * step * k1q, dq + 0.5 * step * k1v),
        )
        k3q, k3v = (
            dq + 0.5 * step * k2v,
            accel(t + 0.5 * step, q + 0.5 * step * k2q, dq + 0.5 * step * k2v),
        )
        k4q, k4v = dq + step * k3v, accel(t + step, q + step * k3q, dq + step * k3v)
        q = q + step / 6.0 * (k1q + 2.0 * k2q + 2.0 * k3q + k4q)
        dq = dq + step / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v)
        qs[k + 1], dqs[k + 1] = q, dq
    return Simulation(t=ts, q=qs, dq=dqs)
