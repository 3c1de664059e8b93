"""The elastic-joint model: the stiffness curve, the modes, the ringing, the settling.

Independent routes: the spring curve against the catalogue's forward formula and its
slopes by finite differences; the modes of one elastic joint against the two-mass
closed forms with M11 from the hand-derived dynamics; the simulation's ringing (the
FFT of its tool error, the tool placed by Pinocchio's FK) against the modal analysis at
three poses; the compiled loop against the Pinocchio loop; the settling times against
a scan of the tool error recomputed by Pinocchio.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from test_motion_limits import DRIVE_EFFORT

from scara.cli import main
from scara.dynamics import lagrange
from scara.dynamics.elastic import (
    ElasticJoints,
    GearStiffness,
    elasticity_from_drives,
    natural_frequencies,
)
from scara.dynamics.servo import JointServo, link_mass_matrix, simulate
from scara.errors import InputError, NonFiniteError
from scara.model import Robot
from scara.motion.jerk import jerk_limits
from scara.motion.limits import limits_from_params, with_payload
from scara.motion.plan import plan_cycle
from scara.motion.settle import settle

#: The packaged file's drives, transcribed from the data sheets it cites (not read from
#: the file): the torsional stiffness of the Harmonic Drive CSF-32-100 (joint 1) and
#: CSF-25-100 (joint 2) (K1, K2, K3 [N m/rad], T1, T2 [N m], the CSF catalogue's table
#: for ratio 80 or more); the rotor inertia of the Yaskawa SGM7J-08A, -04A, -01A and
#: -02A with brake and the input inertia of the gears, belt pulleys and screw nut
#: [kg m^2], through the ratios 100, 100, 50 and 2 pi / 20 mm lead, B = G^2 (J_m + J_in);
#: the 24-bit encoders; the torque limits: the gears' repeated peak torque (333, 157,
#: 18 N m, below motor peak x ratio x efficiency) and joint 4's motor peak 2.23 N m
#: x G x 0.98 x 0.90.
CSF32 = GearStiffness(6.7e4, 1.1e5, 1.2e5, 29.0, 108.0)
CSF25 = GearStiffness(3.1e4, 5.0e4, 5.7e4, 14.0, 48.0)
LEAD_RATIO = 2.0 * math.pi / 0.020
RATIOS = np.array([100.0, 100.0, 50.0, LEAD_RATIO])
ROTOR = RATIOS**2 * np.array(
    [1.59e-4 + 1.69e-4, 0.486e-4 + 0.413e-4, 0.0659e-4 + 0.033e-4, 0.333e-4 + 7.14e-6 + 8.32e-5]
)
DRIVE = np.array(DRIVE_EFFORT)  # the drives' peak joint torques [N m, N]
#: One count of a 24-bit encoder a motor turn, at the joint side [rad, m].
RESOLUTION = 2.0 * math.pi / (2**24 * RATIOS)
#: The drives' numbers against the transcription (float rounding of the products).
DRIVE_RTOL = 1e-12
#: The issue's bar for the ringing against the modal analysis.
FREQUENCY_RTOL = 0.05
#: The compiled and the Pinocchio loops [rad].
LOOP_ATOL = 1e-9
RATE = 4000.0


@pytest.fixture(scope="module")
def joints():
    return ElasticJoints((CSF32, CSF25, None, None), ROTOR)


@pytest.fixture(scope="module")
def servo():
    return JointServo(RATE, RESOLUTION, DRIVE, np.array([10.0, 10.0, 50.0, 50.0]))


def test_elasticity_from_drives_is_the_data_sheets(params):
    e = elasticity_from_drives(params.drives)
    assert e.joints.stiffness == (CSF32, CSF25, None, None)
    np.testing.assert_allclose(e.joints.rotor_inertia, ROTOR, rtol=DRIVE_RTOL)
    np.testing.assert_allclose(e.resolution, RESOLUTION, rtol=DRIVE_RTOL)
    np.testing.assert_allclose(e.effort, DRIVE, rtol=DRIVE_RTOL)


def test_spring_curve_inverts_the_catalogue():
    torque = np.linspace(-300.0, 300.0, 1201)
    np.testing.assert_allclose(CSF32.torque(CSF32.twist(torque)), torque, rtol=1e-12, atol=1e-9)
    # The slopes between the limit torques, by finite differences.
    for t, k in ((20.0, CSF32.k1), (100.0, CSF32.k2), (250.0, CSF32.k3)):
        phi = CSF32.twist(t)
        h = 1e-9
        slope = (CSF32.torque(phi + h) - CSF32.torque(phi - h)) / (2 * h)
        np.testing.assert_allclose(slope, k, rtol=1e-5)
        np.testing.assert_allclose(CSF32.torque(-phi), -t, rtol=1e-12)


def test_one_elastic_joint_matches_the_two_mass_closed_forms(params):
    k, b = 8.0e4, 2.5
    one = ElasticJoints((GearStiffness.linear(k), None, None, None), np.array([b, 0, 0, 0]))
    for theta2 in (0.3, 1.5, 2.6):
        q = np.array([0.0, theta2, 0.0, 0.2])
        m11 = lagrange.mass_matrix(q, params)[0, 0]
        modes = natural_frequencies(link_mass_matrix(params, q), one)
        np.testing.assert_allclose(modes.locked_hz, [math.sqrt(k / m11) / (2 * math.pi)], 1e-12)
        free = math.sqrt(k * (1.0 / m11 + 1.0 / b)) / (2 * math.pi)
        np.testing.assert_allclose(modes.free_hz, [free], rtol=1e-10)


def _ringing(run, params):
    """The spectrum of the tool's velocity error along its main direction: (f [Hz], |X|).

    The tool by Pinocchio's FK; the velocity (differences of the samples) weights the
    spectrum by f, lifting the ringing above the slow, overdamped servo modes' transient.
    """
    robot = Robot(params)
    p = robot.tool_pose(run.q)[:, :3, 3] - robot.tool_pose(run.q_ref)[:, :3, 3]
    p = p - p.mean(axis=0)
    direction = np.linalg.svd(p[:, :2], full_matrices=False)[2][0]
    signal = np.diff(p[:, :2] @ direction) * RATE
    n = len(signal)
    spectrum = np.abs(np.fft.rfft((signal - signal.mean()) * np.hanning(n), 16 * n))
    f = np.fft.rfftfreq(16 * n, 1.0 / RATE)
    return f, spectrum


@pytest.mark.parametrize("theta2", [0.4, 1.2, 2.2])
def test_ringing_matches_the_modes(params, joints, servo, theta2):
    loaded = with_payload(params, 2.0)
    q0 = np.array([0.0, theta2, 0.0, 0.2])
    M = link_mass_matrix(loaded, q0)
    gains = servo.gains(joints, M)
    modes = natural_frequencies(M, joints, gains[:2])
    n = int(RATE)  # one second
    t = np.arange(n) / RATE
    ref = np.tile(q0, (n, 1))
    pluck = np.zeros(4)
    pluck[:2] = 1e-4 * modes.shapes[:, 0] / np.max(np.abs(modes.shapes[:, 0]))
    run = simulate(loaded, joints, servo, t, ref, 0 * ref, 0 * ref, pluck, backend="pinocchio")
    f, spectrum = _ringing(run, loaded)
    # Above the servo's slow, overdamped modes, below the second free mode (barely
    # damped at the stretched pose): between half the first held frequency and the
    # geometric mean of the first two free ones.
    top = math.sqrt(modes.free_hz[0] * modes.free_hz[1])
    above = (f > 0.5 * modes.locked_hz[0]) & (f < top)
    peak = float(f[above][np.argmax(spectrum[above])])
    np.testing.assert_allclose(peak, modes.free_hz[0], rtol=FREQUENCY_RTOL)
    nearest = modes.closed_loop_hz[np.argmin(np.abs(modes.closed_loop_hz - peak))]
    np.testing.assert_allclose(peak, nearest, rtol=FREQUENCY_RTOL)


def test_compiled_loop_matches_pinocchio_loop(params, joints, servo):
    limits = limits_from_params(params)
    motion = plan_cycle(params, limits, "ptp", 2.0)
    t = np.arange(int(0.4 * RATE)) / RATE
    q, qd, qdd = motion.sample(t)
    runs = [
        simulate(motion.params, joints, servo, t, q, qd, qdd, backend=b)
        for b in ("numba", "pinocchio")
    ]
    np.testing.assert_allclose(runs[0].q, runs[1].q, rtol=0, atol=LOOP_ATOL)
    np.testing.assert_allclose(runs[0].theta, runs[1].theta, rtol=0, atol=LOOP_ATOL)


def test_a_run_in_pieces_is_the_same_run(params, joints, servo, monkeypatch):
    """The compiled loop resumed piece after piece (the progress reports in between)
    gives the very run of one call: the state, the encoder's last reading too, carries."""
    import scara.dynamics.servo as servo_module

    limits = limits_from_params(params)
    motion = plan_cycle(params, limits, "ptp", 2.0)
    t = np.arange(int(0.3 * RATE)) / RATE
    q, qd, qdd = motion.sample(t)
    whole = simulate(motion.params, joints, servo, t, q, qd, qdd, backend="numba")
    for backend in ("numba", "pinocchio"):
        size = 7 if backend == "numba" else 400  # periods a piece (the Python loop is slow)
        monkeypatch.setattr(servo_module, "PROGRESS_PERIODS", size)
        n = t.size if backend == "numba" else 1000
        reports: list[int] = []
        run = simulate(
            motion.params,
            joints,
            servo,
            t[:n],
            q[:n],
            qd[:n],
            qdd[:n],
            backend=backend,
            progress=reports.append,
        )
        assert sum(reports) == n and len(reports) == math.ceil(n / size)
        if backend == "numba":
            for a, b in ((run.q, whole.q), (run.theta, whole.theta), (run.u, whole.u)):
                np.testing.assert_array_equal(a, b)
            assert run.saturated == whole.saturated
        else:
            np.testing.assert_allclose(run.q, whole.q[:n], rtol=0, atol=LOOP_ATOL)


@pytest.mark.parametrize("backend", ["numba", "pinocchio"])
def test_a_diverging_run_is_an_error(params, backend):
    """A gear far stiffer than the integration step resolves: NonFiniteError, not NaN
    (nor the compiled solve's LinAlgError)."""
    stiff = GearStiffness.linear(1e10)  # [N m/rad] a mode near 15 kHz on 2.5e-4 s steps
    joints = ElasticJoints((stiff, stiff, None, None), ROTOR)
    servo = JointServo(RATE, RESOLUTION, DRIVE, np.array([10.0, 10.0, 50.0, 50.0]))
    t = np.arange(400) / RATE
    q = np.tile([0.0, 1.0, 0.0, 0.15], (400, 1))
    q[:, 0] = 0.1 * t  # a slow turn of joint 1
    with pytest.raises(NonFiniteError) as info:
        simulate(params, joints, servo, t, q, 0 * q, 0 * q, backend=backend)
    assert "integration step of 0.00025 s" in str(info.value)


def test_settling_times(params, joints, servo):
    limits = limits_from_params(params)
    band = 2e-5
    results = {}
    for name, jerk in (("bang-bang", None), ("jerk", jerk_limits(params))):
        motion = plan_cycle(params, limits, "cartesian", 2.0, jerk=jerk)
        s = settle(motion, joints, servo, band)
        results[name] = s
        robot = Robot(motion.params)
        error = np.linalg.norm(
            robot.tool_pose(s.run.q)[:, :3, 3] - robot.tool_pose(s.run.q_ref)[:, :3, 3], axis=1
        )
        np.testing.assert_allclose(error, s.error, rtol=0, atol=1e-12)
        period = 1.0 / RATE
        for st, end in zip(s.stretches, s.ends, strict=True):
            window = (s.run.t >= end - 1e-12) & (s.run.t < end + s.hold)
            times, err = s.run.t[window], error[window]
            assert math.isfinite(st.settle)
            # After the settling time the error stays in the band to the dwell's end...
            assert np.all(err[times >= end + st.settle - 1e-12] <= band)
            # ...and just before it (when it is not 0) it was out.
            if st.settle > 0.0:
                assert err[np.argmin(np.abs(times - (end + st.settle - period)))] > band
        assert s.settled == pytest.approx(s.commanded + sum(x.settle for x in s.stretches))
    # The jerk limit rings the arm less after the long moves.
    for k in (1, 4):
        bang, smooth = results["bang-bang"].stretches[k], results["jerk"].stretches[k]
        assert smooth.peak_error < bang.peak_error


@pytest.mark.parametrize(
    ("make", "field"),
    [
        (lambda: GearStiffness(0.0, 1.0, 1.0), "stiffness"),
        (lambda: ElasticJoints((None,) * 4, np.zeros(4)), "stiffness"),
        (lambda: ElasticJoints((CSF32, None, None, None), np.zeros(4)), "rotor_inertia"),
        (lambda: JointServo(500.0, RESOLUTION, DRIVE, np.ones(4)), "rate"),
        (lambda: JointServo(9000.0, RESOLUTION, DRIVE, np.ones(4)), "rate"),
    ],
)
def test_bad_elastic_input(make, field):
    with pytest.raises(InputError) as info:
        make()
    assert info.value.name == field


@pytest.mark.parametrize(
    "extra",
    [
        ["--params", "STIFF"],  # no stiffness: neither the drives nor --stiffness
        ["--params", "STIFF", "--stiffness", "1e5"],  # no rotor inertia without it
        ["--band", "0"],
        ["--rate", "20000"],
        ["--stiffness", "1e5", "5e4", "--rotor-inertia", "3"],
        ["--stiffness", "1:2", "--rotor-inertia", "3"],
        ["--drive-torque", "1", "2", "3", "4", "5"],
    ],
)
def test_cli_bad_settle_is_one_line(capsys, stiff_file, extra):
    extra = [str(stiff_file) if word == "STIFF" else word for word in extra]
    assert main(["cycle", "--variant", "ptp", "--settle", *extra]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err


#: The drives' numbers given on the command line (the overrides), the same as the file's.
SETTLE_ARGS = [
    "--stiffness",
    "6.7e4:1.1e5:1.2e5:29:108",
    "3.1e4:5.0e4:5.7e4:14:48",
    "--rotor-inertia",
    *(repr(float(b)) for b in ROTOR[:2]),
    "--drive-torque",
    "333",
    "157",
]


def test_cli_settle_json_and_plot(capsys, tmp_path):
    argv = ["cycle", "--variant", "ptp", "--jerk", "--settle"]
    assert main([*argv, "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["variant"] == "ptp" and out["jerk_limited"] is True and out["band_mm"] == 0.02
    settles = [s["settle_s"] for s in out["segments"]]
    np.testing.assert_allclose(
        out["settled_cycle_time_s"], out["cycle_time_s"] + sum(settles), rtol=1e-12
    )
    assert len(out["natural_frequencies_Hz"]) == len(out["segments"])
    picture = tmp_path / "settle.png"
    # The overrides with the drives' own numbers: the same settled cycle.
    assert main([*argv, *SETTLE_ARGS, "--band", "0.02", "--plot", str(picture)]) == 0
    text = capsys.readouterr().out
    assert f"settled cycle time {out['settled_cycle_time_s']:.4f} s" in text
    assert "+-0.02 mm" in text
    assert picture.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
