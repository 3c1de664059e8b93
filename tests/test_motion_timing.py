"""Time-optimal timing: the limits hold on every sample, it beats the baselines, and an
independent integration of the same problem gives the same segment time.

The independent check is the classical phase-plane method (Bobrow; Shin and McKay): on
a joint-space line q = q_a + s (q_b - q_a), integrate sd^2 forward from rest at the
largest admissible sdd and backward from rest at the smallest, on a fine grid, and take
the lower of the two curves. Its dynamics are the hand-derived closed form, with the
payload folded into link 4, not Pinocchio.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from test_motion_limits import merged_link4

from scara.dynamics import lagrange
from scara.errors import InfeasiblePathError
from scara.model import planning_robot
from scara.motion.limits import limits_from_params, with_payload
from scara.motion.paths import build_path
from scara.motion.plan import CYCLE_RISE, baselines, cycle_waypoints, plan, plan_cycle, usage
from scara.motion.timing import (
    StretchPath,
    quintic_profile,
    shortest_duration,
    trapezoid_profile,
)

#: What "respects each limit" allows on a sample.
LIMIT_SLACK = 0.005
#: Agreement of the time-optimal segment time with the phase-plane integration (1 %
#: asked; measured 2e-9 acceleration-limited, 3e-9 torque-limited, 2e-4 with a
#: velocity-limited cruise, where toppra's grid of 100 meets the corner of the plateau).
SEGMENT_RTOL = 1e-3
#: How much slower the planner may be than the exact optimum with the drives' friction:
#: its tangent and chord bounds of tau_f (scara.motion.drive_torque) cost time where the
#: speed is below the limit, in proportion to the friction (the drives' whole loss,
#: docs/drives.md). Measured: 0.6 % on the vertical stroke, 2.7 % across.
DRIVE_BOUND_RTOL = 0.035
#: Torques of RNEA and of the closed form on the same samples [N m, N].
TORQUE_TOL = 1e-9


def phase_plane_time(params, mass, q_a, q_b, limits, n=20000, drives=False):
    """Time-optimal time of a joint-space line by forward/backward integration.

    With ``drives`` the dynamics are the closed form with the drives' armature, and the
    friction enters exactly: at each state (s, sd) the torque bounds hold the true
    tau_f(q' sd) (no bound of it, unlike the planner's).
    """
    merged = merged_link4(params, mass)
    dyn = lagrange.dynamics_params(merged, drives=drives)
    dq = q_b - q_a
    s = np.linspace(0.0, 1.0, n + 1)
    q = q_a + s[:, None] * dq
    a = lagrange.mass_matrix(q, dyn) @ dq  # tau = a sdd + b sd^2 + c (+ tau_f(dq sd))
    b = lagrange.velocity_term(q, np.broadcast_to(dq, q.shape), dyn)
    c = lagrange.gravity_torque(q, dyn)
    moving = np.abs(dq) > 1e-12
    x_max = float(np.min((limits.velocity[moving] / np.abs(dq[moving])) ** 2))
    acc_max = float(np.min(limits.acceleration[moving] / np.abs(dq[moving])))

    # The integration's 80,000 bound evaluations in plain floats (numpy's scalar
    # indexing would cost most of the test's time). The friction law as docs/drives.md
    # states it, from the parameter file's numbers: Fc tanh(qd / v_s) + Fv qd.
    a, b, c, effort, rate = a.tolist(), b.tolist(), c.tolist(), limits.effort.tolist(), dq.tolist()
    laws = (
        [
            (d.friction.coulomb, d.friction.viscous, d.friction.smooth_velocity)
            for d in params.drives.drives
        ]
        if drives
        else [(0.0, 0.0, 1.0)] * 4
    )

    def bounds(k, x):
        lo, hi = -acc_max, acc_max
        sd = math.sqrt(max(x, 0.0))
        ak, bk, ck = a[k], b[k], c[k]
        for j in range(4):
            if abs(ak[j]) < 1e-12:
                continue
            fc, fv, vs = laws[j]
            f = fc * math.tanh(rate[j] * sd / vs) + fv * rate[j] * sd
            t1 = (-effort[j] - bk[j] * x - ck[j] - f) / ak[j]
            t2 = (effort[j] - bk[j] * x - ck[j] - f) / ak[j]
            lo, hi = max(lo, min(t1, t2)), min(hi, max(t1, t2))
        return lo, hi

    ds = 1.0 / n
    fwd = np.zeros(n + 1)
    for k in range(n):  # midpoint rule on d(sd^2)/ds = 2 sdd
        mid = fwd[k] + ds * bounds(k, fwd[k])[1]
        fwd[k + 1] = min(x_max, fwd[k] + 2.0 * ds * bounds(k, mid)[1])
    bwd = np.zeros(n + 1)
    for k in range(n, 0, -1):
        mid = bwd[k] - ds * bounds(k, bwd[k])[0]
        bwd[k - 1] = min(x_max, bwd[k] - 2.0 * ds * bounds(k, mid)[0])
    sd = np.sqrt(np.minimum(fwd, bwd))
    return float(np.sum(2.0 * ds / (sd[:-1] + sd[1:])))


@pytest.fixture(scope="module")
def limits(params):
    return limits_from_params(params)


@pytest.fixture(scope="module")
def rigid(params):
    """The arm without drives: the planner's rigid-body path, with a test's limits."""
    return dataclasses.replace(params, drives=None)


#: A test's limits for the rigid arm (the numbers the project once planned with).
RIGID_LIMITS = {
    "velocity": [*np.radians([386.0, 720.0, 1200.0]), 1.1],
    "acceleration": [40.0, 80.0, 200.0, 20.0],
    "effort": [100.0, 100.0, 100.0, 500.0],
}


@pytest.mark.parametrize(
    "override",
    [
        {},  # joint 1's acceleration limit binds
        {"effort": [60.0, 60.0, 60.0, 500.0]},  # torque-limited
        {"velocity": [2.0, 12.0, 20.0, 1.1]},  # velocity-limited cruise
    ],
    ids=["acceleration", "torque", "velocity"],
)
def test_segment_time_matches_phase_plane_integration(rigid, geometry, override):
    limits = limits_from_params(rigid, **{**RIGID_LIMITS, **override})
    loaded = with_payload(rigid, 2.0)
    path = build_path(cycle_waypoints()[1:3], "joint", geometry)
    motion = plan(path, loaded, limits)
    q_a, q_b = path.waypoints_q
    expected = phase_plane_time(rigid, 2.0, q_a, q_b, limits)
    np.testing.assert_allclose(motion.duration, expected, rtol=SEGMENT_RTOL)


@pytest.mark.parametrize("segment", [0, 1], ids=["vertical stroke", "across"])
def test_drives_segment_time_against_phase_plane_with_exact_friction(
    params, limits, geometry, segment
):
    """With the drives the planner bounds the friction (tangent and chord, drive_torque):
    never faster than the exact optimum, and slower by at most DRIVE_BOUND_RTOL."""
    loaded = with_payload(params, 2.0)
    path = build_path(cycle_waypoints()[segment : segment + 2], "joint", geometry)
    motion = plan(path, loaded, limits)
    q_a, q_b = path.waypoints_q
    exact = phase_plane_time(params, 2.0, q_a, q_b, limits, drives=True)
    assert motion.duration >= exact * (1.0 - SEGMENT_RTOL), (motion.duration, exact)
    assert motion.duration <= exact * (1.0 + DRIVE_BOUND_RTOL), (motion.duration, exact)


def test_vertical_stroke_is_the_acceleration_bang_bang(rigid):
    # 25 mm of joint 4 at 20 m/s^2: peak speed sqrt(h a) = 0.71 m/s < 1.1 m/s and the
    # force (5 + 2) kg (20 + 9.81) m/s^2 = 209 N < 500 N, so T = 2 sqrt(h / a).
    limits = limits_from_params(rigid, **RIGID_LIMITS)
    motion = plan_cycle(rigid, limits, "cartesian", 2.0)
    expected = 2.0 * math.sqrt(CYCLE_RISE / limits.acceleration[3])
    for k in (0, 2, 3, 5):
        np.testing.assert_allclose(motion.stretches[k].duration, expected, rtol=1e-6)


@pytest.mark.parametrize("variant", ["cartesian", "ptp"])
@pytest.mark.parametrize("blend", [0.0, 0.4])
@pytest.mark.parametrize("payload", [0.0, 2.0])
def test_every_sample_respects_every_limit(params, limits, variant, blend, payload):
    motion = plan_cycle(params, limits, variant, payload, blend=blend)
    used = usage(motion, step=2e-4)
    # (no acceleration limit with the drives: that fraction is nan, no use to report)
    assert np.all(np.isnan(used.fraction["acceleration"]))
    for kind in ("velocity", "effort"):
        assert np.all(used.fraction[kind] <= 1.0 + LIMIT_SLACK), (kind, used.fraction[kind])
    # Something is at its limit: the timing is not merely feasible.
    assert max(float(used.fraction[k].max()) for k in ("velocity", "effort")) > 1.0 - LIMIT_SLACK
    # The torques the check used (RNEA of the URDF with the payload) are those of the
    # closed form with the payload folded into link 4.
    traj = motion.trajectory(step=5e-3)
    dyn = lagrange.dynamics_params(merged_link4(params, payload), drives=True)
    np.testing.assert_allclose(
        traj.tau, lagrange.inverse_dynamics(traj.q, traj.dq, traj.ddq, dyn), atol=TORQUE_TOL
    )


def test_samples_are_consistent_derivatives(params, limits):
    motion = plan_cycle(params, limits, "cartesian", 2.0)
    t = np.linspace(0.01, motion.duration - 0.01, 301)
    h = 1e-6
    q_p, q_m = motion.sample(t + h)[0], motion.sample(t - h)[0]
    dq = motion.sample(t)[1]
    np.testing.assert_allclose(dq, (q_p - q_m) / (2 * h), rtol=0, atol=1e-5)
    # At rest at every corner, at the end where it started.
    for st in motion.stretches:
        for at in (st.start, st.start + st.duration):
            np.testing.assert_allclose(motion.sample(at)[1], 0.0, atol=1e-9)
    np.testing.assert_allclose(motion.sample(motion.duration)[0], motion.sample(0.0)[0], atol=1e-12)


@pytest.mark.parametrize("variant", ["cartesian", "ptp"])
def test_no_slower_than_the_baselines(params, limits, variant):
    motion = plan_cycle(params, limits, variant, 2.0)
    times = baselines(motion)
    for shape in ("quintic", "trapezoid"):
        for k, st in enumerate(motion.stretches):
            assert st.duration <= times[shape][k] * (1.0 + 1e-6), (shape, k)
    assert motion.duration < sum(times["quintic"])


def test_baseline_duration_is_the_tightest_uniform_scaling(params, limits):
    """At its T the quintic touches a limit exactly, and holds all of them."""
    motion = plan_cycle(params, limits, "cartesian", 2.0)
    robot = planning_robot(motion.params)
    sp = motion.stretches[1].path
    tau = np.linspace(0.0, 1.0, 1001)

    def rigid_and_armature(q, qd, qdd):
        return robot.inverse_dynamics(q, qd, qdd, friction=False)

    for profile in (quintic_profile(tau), trapezoid_profile(tau, 0.3)):
        T = shortest_duration(
            sp, limits, rigid_and_armature, profile, friction=robot.drives.friction_torque
        )
        sigma, dsigma, ddsigma = profile
        q, dq, ddq = sp.evaluate(sp.length * sigma)
        sd = sp.length * dsigma / T
        sdd = sp.length * ddsigma / T**2
        qd = dq * sd[:, None]
        qdd = dq * sdd[:, None] + ddq * (sd**2)[:, None]
        used = max(
            np.max(np.abs(qd) / limits.velocity),
            np.max(np.abs(qdd) / limits.acceleration),
            np.max(np.abs(robot.inverse_dynamics(q, qd, qdd)) / limits.effort),
        )
        np.testing.assert_allclose(used, 1.0, rtol=1e-9)


def test_end_velocity_is_reached(params, limits, geometry):
    path = build_path(cycle_waypoints()[1:3], "joint", geometry)
    motion = plan(path, params, limits, sd_end=0.5)
    st = motion.stretches[0]
    q_dot_end = motion.sample(st.duration - 1e-12)[1][0]
    np.testing.assert_allclose(q_dot_end, st.path.evaluate([st.path.length])[1][0] * 0.5, atol=1e-6)


def test_unreachable_start_velocity_is_infeasible(params, limits, geometry):
    path = build_path(cycle_waypoints()[1:3], "cartesian", geometry)
    with pytest.raises(InfeasiblePathError) as info:
        plan(path, params, limits, sd_start=100.0)
    assert info.value.segment == 0


def test_stretch_path_matches_its_pieces(geometry):
    path = build_path(cycle_waypoints(), ["cartesian"] * 6, geometry, blend=0.3)
    sp = StretchPath(path.stretches[0])
    for k, piece in enumerate(path.stretches[0]):
        s = np.linspace(0, piece.length, 5)[1:-1]
        for a, b in zip(sp.evaluate(sp.offsets[k] + s), piece.evaluate(s), strict=True):
            np.testing.assert_allclose(a, b, rtol=0, atol=1e-12)
