"""The adaptive law's anti-windup: its estimates hold while its torque exceeds a drive's
peak (conditional adaptation), and only then.

The law's rate is recomputed here from its definition (the array regressor of
:mod:`scara.control.regressor`, which tests/test_control_model.py checks against
Pinocchio, not the controller's hot-path one; s = de + lambda e, d a_hat/dt =
-Gamma Y^T s); the windup itself is shown on the standard cycle, whose
time-optimal plan runs the drives to their peaks: adapting through the saturation, the
arm does not settle.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from test_motion_limits import DERIVED_RTOL, DRIVE_EFFORT

from scara.control.base import ControlModel
from scara.control.benchmark import BANDWIDTH, SETTLE, metrics
from scara.control.loop import run
from scara.control.passivity import Adaptive
from scara.control.plant import Plant
from scara.control.regressor import regressor
from scara.control.tasks import task

#: A state and reference away from every singular configuration [rad x3, m].
Q = np.array([0.4, 1.1, -0.3, 0.15])
DQ = np.array([0.5, -0.8, 1.2, 0.05])
REF = (Q + np.array([0.01, -0.02, 0.03, 0.002]), DQ * 0.9, np.array([2.0, -3.0, 4.0, 0.5]))
#: The law's rate against the one computed here (the same products in another order).
RATE_RTOL = 1e-12
#: gamma ten times the default: adapting through the saturation, the cycle winds up.
GAMMA = 1.0
#: Settled error [m] the cycle keeps with the hold (measured 2.3e-5) and exceeds without
#: it (measured 5.8e-3): 0.2 s at rest after the motion.
SETTLED_HELD, SETTLED_WOUND = 1e-4, 1e-3


@pytest.fixture(scope="module")
def law(params):
    model = ControlModel(params)
    return Adaptive.tuned(model, Q, BANDWIDTH, gamma=GAMMA)


def rate_by_definition(law):
    """-Gamma Y^T s at Q, DQ, REF, from the regressor and the definitions."""
    e, de = Q - REF[0], DQ - REF[1]
    s = de + law.lam * e
    y = regressor(Q, DQ, REF[1] - law.lam * e, REF[2] - law.lam * de, law.basis)
    return -law.gamma * (y.T @ s), y @ law.a - law.kd * s


def test_the_limits_are_the_drives_peaks(params, law):
    """The law holds where a drive can give no more: its limits are where the simulated
    plant clips the torque, and the drives' peaks worked out by hand from the data
    sheets' numbers (tests/test_motion_limits.py's DRIVE_EFFORT)."""
    np.testing.assert_array_equal(Plant(params).applied(1e6 * law.limits), law.limits)
    np.testing.assert_allclose(law.limits, DRIVE_EFFORT, rtol=DERIVED_RTOL)


def test_within_the_limits_the_rate_is_slotine_and_lis(law):
    want_rate, want_tau = rate_by_definition(law)
    tau, rate = law.step(0.0, law.a.copy(), Q, DQ, REF)
    assert np.all(np.abs(tau) <= law.limits)  # the premise: inside the drives' peaks
    np.testing.assert_allclose(tau, want_tau, rtol=RATE_RTOL)
    np.testing.assert_allclose(rate, want_rate, rtol=RATE_RTOL, atol=0.0)
    assert np.any(rate != 0.0)


def test_over_a_limit_the_estimates_hold_and_the_torque_is_unchanged(law):
    want_rate, want_tau = rate_by_definition(law)
    j = int(np.argmax(np.abs(want_tau)))
    tight = law.limits.copy()
    tight[j] = 0.5 * abs(want_tau[j])  # only joint j is over its peak
    tau, rate = dataclasses.replace(law, limits=tight).step(0.0, law.a.copy(), Q, DQ, REF)
    np.testing.assert_allclose(tau, want_tau, rtol=RATE_RTOL)
    assert np.all(rate == 0.0)
    # without limits the law adapts whatever its torque
    _, free = dataclasses.replace(law, limits=None).step(0.0, law.a.copy(), Q, DQ, REF)
    np.testing.assert_allclose(free, want_rate, rtol=RATE_RTOL, atol=0.0)


def test_without_the_hold_the_saturating_cycle_winds_up(params, law):
    """The exact model on the standard cycle: held, the arm settles; adapting through
    the saturation, the estimates wander and it does not."""
    cycle = task(params, "cycle")
    plant = Plant(cycle.params)
    model = ControlModel(cycle.params)
    q0 = cycle.reference(np.zeros(1))[0][0]
    held = Adaptive.tuned(model, q0, BANDWIDTH, gamma=GAMMA)
    settled, drift = [], []
    for controller in (held, dataclasses.replace(held, limits=None)):
        done = run(controller, plant, cycle.reference, cycle.duration + SETTLE)
        assert done.saturated  # the plan saturates the drives either way
        settled.append(metrics(done, plant, cycle.duration).settled_error)
        drift.append(float(np.max(np.abs(done.x[-1] - held.a) / np.maximum(abs(held.a), 1e-12))))
    assert settled[0] < SETTLED_HELD < SETTLED_WOUND < settled[1], settled
    assert drift[0] < drift[1], drift
