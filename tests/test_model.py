"""The Pinocchio wrapper: loading, input checks, frames, limits, threads."""

from __future__ import annotations

import threading
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from helpers import run_in_threads
from hypothesis import given, settings
from hypothesis import strategies as st

from scara.errors import InputError, JointLimitError, ParameterError
from scara.model import Robot
from scara.params import load_params

ROOT = Path(__file__).resolve().parents[1]


def test_committed_urdf_and_generated_model_agree(robot):
    from_file = Robot(urdf_path=ROOT / "urdf" / "scara.urdf")
    rng = np.random.default_rng(3)
    for _ in range(100):
        q = np.append(rng.uniform(-3, 3, 3), rng.uniform(0.1, 0.3))
        np.testing.assert_array_equal(from_file.tool_pose(q), robot.tool_pose(q))


def test_urdf_that_does_not_match_the_parameters_is_refused():
    panda = ROOT / "tests" / "data" / "panda_mdh.toml"
    with pytest.raises(ParameterError, match="do not match"):
        Robot(load_params(panda), urdf_path=ROOT / "urdf" / "scara.urdf")


def test_unloadable_urdf(tmp_path):
    bad = tmp_path / "bad.urdf"
    bad.write_text(
        "<robot name='x'><link name='a'/><joint name='j' type='revolute'>"
        "<parent link='a'/><child link='nowhere'/></joint></robot>"
    )
    with pytest.raises(ParameterError, match="Pinocchio cannot load"):
        Robot(urdf_path=bad)


def test_limit_violations_carry_the_facts(robot):
    errors = robot.limit_violations([0.0, 4.0, 0.0, 0.4195398])
    assert [e.joint for e in errors] == ["joint2", "joint4"]
    e = errors[1]
    assert isinstance(e, JointLimitError)
    assert (e.value, e.lower, e.upper, e.unit) == (0.4195398, 0.102, 0.302, "m")
    assert str(e) == "joint4 = 419.54 mm is outside its limits [102, 302] mm"
    assert robot.limit_violations([0.0, 0.0, 0.0, 0.2]) == []


@pytest.mark.parametrize("bad", [[0, 0, 0], [0, 0, np.nan, 0.2], [[0, 0, 0, 0.2, 1]]])
def test_bad_q(robot, bad):
    with pytest.raises(InputError):
        robot.tool_pose(bad)


def test_unknown_frame(robot):
    with pytest.raises(InputError, match="no frame 'link9'"):
        robot.frame_pose(np.zeros(4), "link9")


def test_frame_poses_names(robot):
    poses = robot.frame_poses([0.1, 0.2, 0.3, 0.2])
    assert list(poses) == ["base_link", "link1", "link2", "link3", "link4", "tool0"]
    np.testing.assert_array_equal(poses["base_link"], np.eye(4))
    np.testing.assert_array_equal(poses["tool0"], robot.tool_pose([0.1, 0.2, 0.3, 0.2]))


def test_unchecked_calls_equal_the_checked_ones(robot):
    """check=False only skips the input checks: same numbers, same Pinocchio calls."""
    rng = np.random.default_rng(71)
    for _ in range(50):
        q = np.append(rng.uniform(-3, 3, 3), rng.uniform(0.1, 0.3))
        dq, ddq = rng.uniform(-2, 2, 4), rng.uniform(-5, 5, 4)
        np.testing.assert_array_equal(robot.tool_pose(q, check=False), robot.tool_pose(q))
        np.testing.assert_array_equal(robot.jacobian(q, check=False), robot.jacobian(q))
        np.testing.assert_array_equal(
            robot.inverse_dynamics(q, dq, ddq, check=False), robot.inverse_dynamics(q, dq, ddq)
        )
        np.testing.assert_array_equal(robot.mass_matrix(q, check=False), robot.mass_matrix(q))
        # the fast path and the general (list, batch) path agree
        np.testing.assert_array_equal(robot.tool_pose(list(q)), robot.tool_pose(q))
        np.testing.assert_array_equal(robot.mass_matrix(q[None])[0], robot.mass_matrix(q))
        tau = rng.uniform(-50, 50, 4)
        np.testing.assert_array_equal(
            robot.forward_dynamics(list(q), list(dq), list(tau)),
            robot.forward_dynamics(q, dq, tau),
        )


def test_pinocchio_crba_returns_the_full_symmetric_matrix(robot):
    """Robot.mass_matrix relies on Pinocchio's Python crba copying the upper triangle
    (the C++ CRBA fills) into the lower one: exactly symmetric, not just close."""
    rng = np.random.default_rng(72)
    for _ in range(200):
        M = robot.mass_matrix(np.append(rng.uniform(-3, 3, 3), rng.uniform(0.1, 0.3)))
        np.testing.assert_array_equal(M, M.T)
        assert np.all(np.linalg.eigvalsh(M) > 0)


@pytest.mark.parametrize(
    "bad",
    [
        np.array([0.0, np.nan, 0.0, 0.2]),
        np.array([0.0, 0.0, np.inf, 0.2]),
        np.array([0, 0, 0, 1]),  # int dtype: the general path
        np.zeros(5),
    ],
)
def test_the_fast_path_still_checks(robot, bad):
    if np.issubdtype(bad.dtype, np.integer):
        np.testing.assert_array_equal(robot.tool_pose(bad), robot.tool_pose(bad.astype(float)))
        return
    for call in (
        robot.tool_pose,
        robot.jacobian,
        robot.mass_matrix,
        lambda q: robot.inverse_dynamics(q, np.zeros(4), np.zeros(4)),
    ):
        with pytest.raises(InputError):
            call(bad)


def test_the_fast_path_refuses_a_non_finite_value_in_any_joint(robot):
    """NaN, +inf and -inf in each of the four joints, in each argument: InputError from
    the fast path's checks (a float64 (4,) array), for every checked method."""
    z = np.zeros(4)
    calls = {
        "tool_pose": lambda q: robot.tool_pose(q),
        "jacobian": lambda q: robot.jacobian(q),
        "mass_matrix": lambda q: robot.mass_matrix(q),
        "rnea q": lambda q: robot.inverse_dynamics(q, z, z),
        "rnea dq": lambda q: robot.inverse_dynamics(z + 0.2, q, z),
        "rnea ddq": lambda q: robot.inverse_dynamics(z + 0.2, z, q),
        "aba q": lambda q: robot.forward_dynamics(q, z, z),
        "aba dq": lambda q: robot.forward_dynamics(z + 0.2, q, z),
        "aba tau": lambda q: robot.forward_dynamics(z + 0.2, z, q),
    }
    for name, call in calls.items():
        for k in range(4):
            for bad in (np.nan, np.inf, -np.inf):
                q = np.array([0.3, -0.4, 0.5, 0.2])
                q[k] = bad
                with pytest.raises(InputError, match="finite"):
                    call(q)
                    pytest.fail(f"{name} took {q}")


def _raw_rnea(robot, q, dq, ddq):
    return pin.rnea(robot.model, robot.model.createData(), q, dq, ddq)


def _raw_aba(robot, q, dq, tau):
    friction = 0.0 if robot.drives is None else robot.drives.friction_torque(dq)
    return pin.aba(robot.model, robot.model.createData(), q, dq, tau - friction)


#: Each fast path that checks only its result: (argument names, the third argument's
#: range [rad/s^2 or N m], the raw Pinocchio computation, the Robot method).
RESULT_CHECKED = {
    "rnea": (("q", "dq", "ddq"), 2.0, _raw_rnea, lambda robot: robot.inverse_dynamics),
    "aba": (("q", "dq", "tau"), 60.0, _raw_aba, lambda robot: robot.forward_dynamics),
}


@pytest.mark.parametrize("drives", [False, True])
@pytest.mark.parametrize("algorithm", sorted(RESULT_CHECKED))
def test_a_non_finite_input_makes_the_result_non_finite(algorithm, drives):
    """What the RNEA and ABA fast paths' single check of their result rests on
    (scara.checks.float64_arrays4): Pinocchio's RNEA, and its ABA of tau minus the
    drives' friction, with and without the drives' armature and friction, turn a NaN or
    an infinity in any entry of any input into a result that is not all finite, at
    random states; the checked call then raises InputError naming that argument. At the
    finite states the fast path gives the general (batch) path's answer, bit for bit."""
    names, span, raw, method = RESULT_CHECKED[algorithm]
    robot = Robot(drives=drives)
    call = method(robot)
    rng = np.random.default_rng(11)
    for _ in range(10):
        state = [rng.uniform(-2.0, 2.0, 4), rng.uniform(-2.0, 2.0, 4), rng.uniform(-span, span, 4)]
        state[0][3] = rng.uniform(0.11, 0.29)  # [m] joint 4 within its stroke
        np.testing.assert_array_equal(call(*state), call(*(a[None] for a in state))[0])
        for arg, name in enumerate(names):
            for k in range(4):
                for bad in (np.nan, np.inf, -np.inf):
                    s = [a.copy() for a in state]
                    s[arg][k] = bad
                    with np.errstate(all="ignore"):
                        result = raw(robot, *s)
                    assert not np.isfinite(result).all(), (name, k, bad)
                    with pytest.raises(InputError, match=rf"^{name}: must be finite") as info:
                        call(*s)
                    assert info.value.name == name


def test_other_byte_orders_and_dtypes_give_the_native_results(robot):
    """Pinocchio reads a big-endian array's bytes as native doubles (garbage): such
    arrays, like float32 and integer ones, take the general path and its conversion."""
    q = np.array([0.3, -0.4, 0.5, 0.2])
    for other in (q.astype(">f8"), q.astype(np.float32).astype(">f4"), q.astype(np.float16)):
        native = other.astype(np.float64)
        np.testing.assert_array_equal(robot.tool_pose(other), robot.tool_pose(native))
        np.testing.assert_array_equal(robot.jacobian(other), robot.jacobian(native))
        np.testing.assert_array_equal(robot.mass_matrix(other), robot.mass_matrix(native))
        np.testing.assert_array_equal(
            robot.inverse_dynamics(other, other, other),
            robot.inverse_dynamics(native, native, native),
        )
    big = q.astype(">f8")
    np.testing.assert_allclose(robot.jacobian(big), robot.jacobian(q), rtol=0, atol=1e-15)


# ------------------------------------------------------------------ inputs, frames


def test_jacobian_frames(robot):
    """frame= names the axes (base, tool, task); the older reference= names still work."""
    q = np.array([0.4, -0.9, 1.3, 0.2])
    J_base, J_tool = robot.jacobian(q), robot.jacobian(q, "tool")
    np.testing.assert_array_equal(robot.jacobian(q, "task"), J_base[[0, 1, 2, 5]])
    np.testing.assert_array_equal(robot.jacobian(q, reference="world_aligned"), J_base)
    np.testing.assert_array_equal(robot.jacobian(q, reference="local"), J_tool)
    np.testing.assert_array_equal(robot.jacobian(q, "local"), J_tool)
    # the tool's own axes: R^T of the base-axes twist, R = T_base_tool's rotation
    R = robot.tool_pose(q)[:3, :3]
    np.testing.assert_allclose(J_tool[:3], R.T @ J_base[:3], rtol=0, atol=1e-15)
    np.testing.assert_allclose(J_tool[3:], R.T @ J_base[3:], rtol=0, atol=1e-15)
    dq = np.array([0.3, -0.2, 0.5, 0.1])
    np.testing.assert_array_equal(
        robot.jacobian_time_variation(q, dq, "task"),
        robot.jacobian_time_variation(q, dq)[[0, 1, 2, 5]],
    )
    with pytest.raises(InputError, match="frame: must be one of base, tool, task"):
        robot.jacobian(q, "world")
    with pytest.raises(InputError, match="no frame 'link9'"):
        robot.jacobian(q, at="link9")


def test_accepted_inputs_give_the_float64_results(robot):
    """float32, integers and lists are converted: the results of the float64 array."""
    q64 = np.array([1.0, -2.0, 0.0, 0.25])
    for q in (q64.astype(np.float32), [1, -2, 0, 0.25], (1.0, -2.0, 0.0, 0.25), q64[::-1][::-1]):
        np.testing.assert_array_equal(robot.tool_pose(q), robot.tool_pose(q64))
        np.testing.assert_array_equal(robot.jacobian(q), robot.jacobian(q64))
        np.testing.assert_array_equal(robot.mass_matrix(q), robot.mass_matrix(q64))
        np.testing.assert_array_equal(
            robot.inverse_dynamics(q, q, q), robot.inverse_dynamics(q64, q64, q64)
        )
    np.testing.assert_array_equal(
        robot.tool_pose(np.array([1, -2, 0, 0])), robot.tool_pose([1.0, -2.0, 0.0, 0.0])
    )
    strided = np.zeros((4, 3))
    strided[:, 1] = q64  # a float64 (4,) view that is not contiguous: the fast path
    np.testing.assert_array_equal(robot.tool_pose(strided[:, 1]), robot.tool_pose(q64))
    # check=False with something other than a float64 (4,) array still computes
    np.testing.assert_array_equal(robot.tool_pose(list(q64), check=False), robot.tool_pose(q64))


#: What the checks must refuse, with the words of the message.
REFUSED = [
    (np.array([0.0, 0.5, 0.0, 0.2]) + 1j, "real numbers, got complex"),
    ([0.0, 0.5, 0.0, 0.2j], "real numbers, got complex"),
    ("0 0.5 0 0.2", "must be numbers, got the str"),
    (["0", "0.5", "0", "0.2"], "real numbers, got strings"),
    ([True, False, True, False], "real numbers, got booleans"),
    ([[0.0, 0.5], [0.0, 0.2, 0.1]], "regular array"),
    ([0.0, None, 0.0, 0.2], "real numbers, got Python objects"),
    (np.zeros(5), "shape"),
    (np.zeros((4, 1)), "shape"),
    (np.array(0.5), "shape"),
    (np.array([0.0, np.nan, 0.0, 0.2]), "finite"),
    (np.array([0.0, 0.0, -np.inf, 0.2]), "finite"),
]


@pytest.mark.parametrize(("bad", "words"), REFUSED)
def test_bad_inputs_are_refused_by_every_method(robot, bad, words):
    z = np.zeros(4)
    calls = [
        robot.tool_pose,
        lambda q: robot.frame_pose(q, "link2"),
        robot.jacobian,
        lambda q: robot.jacobian(q, "tool"),
        lambda q: robot.jacobian_time_variation(q, z),
        robot.frame_poses,
        robot.check_q,
        robot.limit_violations,
        robot.mass_matrix,
        lambda q: robot.inverse_dynamics(q, z, z),
        lambda q: robot.inverse_dynamics(z, q, z),
        lambda q: robot.inverse_dynamics(z, z, q),
        lambda q: robot.coriolis_matrix(z, q),
        robot.gravity_torque,
        lambda q: robot.nonlinear_effects(q, z),
        lambda q: robot.forward_dynamics(z, z, q),
        lambda q: robot.base_wrench(q, z, z),
        lambda q: robot.kinetic_energy(z, q),
        robot.potential_energy,
    ]
    for call in calls:
        with pytest.raises(InputError, match=words):
            call(bad)


def test_torques_too_large_to_be_finite_are_refused(robot):
    q = np.array([0.1, 0.2, 0.3, 0.2])
    with pytest.raises(InputError, match="too large"):
        robot.inverse_dynamics(q, np.array([1e200, 0.0, 0.0, 0.0]), np.zeros(4))
    with pytest.raises(InputError, match="too large"):
        robot.inverse_dynamics(q, np.zeros(4), np.array([1e308, 1e308, 0.0, 0.0]))


@settings(max_examples=200)
@given(
    st.lists(
        st.one_of(
            st.floats(allow_nan=True, allow_infinity=True),
            st.integers(-(10**20), 10**20),
            st.complex_numbers(),
            st.text(max_size=3),
            st.booleans(),
            st.none(),
        ),
        min_size=0,
        max_size=6,
    )
)
def test_property_any_list_is_a_result_or_an_input_error(values):
    """Whatever a list holds, a Robot method returns finite numbers or raises
    InputError (never another exception, never garbage)."""
    robot = _shared_robot()
    try:
        T = robot.tool_pose(values)
    except InputError:
        return
    assert len(values) == 4 and all(
        isinstance(v, int | float) and not isinstance(v, bool) for v in values
    )
    assert np.isfinite(T).all()
    np.testing.assert_array_equal(T, robot.tool_pose(np.array(values, dtype=float)))


_ROBOT: list[Robot] = []


def _shared_robot() -> Robot:
    if not _ROBOT:
        _ROBOT.append(Robot())
    return _ROBOT[0]


# ------------------------------------------------------------------ threads


def _every_method(robot: Robot):
    """(name, call(q, dq, ddq)) for every public method of Robot."""
    return [
        ("tool_pose", lambda q, dq, ddq: robot.tool_pose(q)),
        ("tool_pose batch", lambda q, dq, ddq: robot.tool_pose(np.stack([q, dq]))),
        ("frame_pose", lambda q, dq, ddq: robot.frame_pose(q, "link2")),
        ("frame_poses", lambda q, dq, ddq: np.stack(list(robot.frame_poses(q).values()))),
        ("jacobian", lambda q, dq, ddq: robot.jacobian(q)),
        ("jacobian tool", lambda q, dq, ddq: robot.jacobian(q, "tool", at="link3")),
        ("jacobian_time_variation", lambda q, dq, ddq: robot.jacobian_time_variation(q, dq)),
        ("inverse_dynamics", lambda q, dq, ddq: robot.inverse_dynamics(q, dq, ddq)),
        ("mass_matrix", lambda q, dq, ddq: robot.mass_matrix(q)),
        ("coriolis_matrix", lambda q, dq, ddq: robot.coriolis_matrix(q, dq)),
        ("gravity_torque", lambda q, dq, ddq: robot.gravity_torque(q)),
        ("nonlinear_effects", lambda q, dq, ddq: robot.nonlinear_effects(q, dq)),
        ("forward_dynamics", lambda q, dq, ddq: robot.forward_dynamics(q, dq, ddq)),
        ("base_wrench", lambda q, dq, ddq: robot.base_wrench(q, dq, ddq)),
        ("kinetic_energy", lambda q, dq, ddq: robot.kinetic_energy(q, dq)),
        ("potential_energy", lambda q, dq, ddq: robot.potential_energy(q)),
        (
            "limit_violations",
            lambda q, dq, ddq: np.array([e.value for e in robot.limit_violations(q + 4)]),
        ),
        ("check_q", lambda q, dq, ddq: robot.check_q(list(q))),
    ]


def test_a_shared_robot_gives_serial_results_in_threads():
    """8 threads calling every method of one Robot, a thread switch every microsecond:
    each result equals the serial one exactly (each thread computes in its own Data)."""
    robot = Robot()
    rng = np.random.default_rng(73)
    n = 150
    q = np.c_[rng.uniform(-3, 3, (n, 3)), rng.uniform(0.1, 0.3, n)]
    dq, ddq = rng.uniform(-2, 2, (n, 4)), rng.uniform(-5, 5, (n, 4))
    methods = _every_method(robot)
    serial = {name: [call(q[k], dq[k], ddq[k]) for k in range(n)] for name, call in methods}
    wrong: list[str] = []

    def work(seed: int) -> None:
        order = np.random.default_rng(seed).permutation(n)
        for name, call in methods:
            for k in order:
                if not np.array_equal(call(q[k], dq[k], ddq[k]), serial[name][k]):
                    wrong.append(name)

    run_in_threads(work)
    assert wrong == []
    assert robot.data is robot.data  # the calling thread's own Data, kept
    other: list[object] = []
    t = threading.Thread(target=lambda: other.append(robot.data))
    t.start()
    t.join()
    assert other[0] is not robot.data


def test_one_data_is_safe_for_single_pinocchio_calls_and_not_for_two():
    """What CALLS_ARE_ATOMIC relies on, and that sharing would show if it failed: threads
    sharing one Data through single calls that return a new array (Jacobian, RNEA,
    CRBA, ABA) get the serial results; through two calls in a row (forwardKinematics, then
    updateFramePlacement) they read each other's configurations. The second is shown
    whatever the scheduling: two threads in lockstep, each making its first call before
    either makes its second."""
    import pinocchio as pin

    from scara.model import CALLS_ARE_ATOMIC

    robot = Robot()
    model, frame, shared = robot.model, robot.tool_frame_id, robot.model.createData()
    rng = np.random.default_rng(74)
    n = 300
    q = np.c_[rng.uniform(-3, 3, (n, 3)), rng.uniform(0.1, 0.3, n)]
    dq, ddq = rng.uniform(-2, 2, (n, 4)), rng.uniform(-5, 5, (n, 4))
    lwa = pin.LOCAL_WORLD_ALIGNED

    single = {
        "jacobian": lambda k: pin.computeFrameJacobian(model, shared, q[k], frame, lwa),
        "rnea": lambda k: pin.rnea(model, shared, q[k], dq[k], ddq[k]),
        "crba": lambda k: pin.crba(model, shared, q[k]),
        "aba": lambda k: pin.aba(model, shared, q[k], dq[k], ddq[k]),
    }
    serial = {name: [call(k) for k in range(n)] for name, call in single.items()}
    wrong = dict.fromkeys(single, 0)

    def work(seed: int) -> None:
        order = np.random.default_rng(seed).permutation(n)
        for _ in range(3):
            for name, call in single.items():
                for k in order:
                    if not np.array_equal(call(k), serial[name][k]):
                        wrong[name] += 1

    run_in_threads(work)
    if CALLS_ARE_ATOMIC:
        assert wrong == dict.fromkeys(single, 0)

    fk = []
    for k in range(n):
        data = model.createData()
        pin.forwardKinematics(model, data, q[k])
        fk.append(pin.updateFramePlacement(model, data, frame).homogeneous)
    lockstep, rounds = threading.Barrier(2), 20
    read = {0: [], 1: []}

    def two_calls(thread: int) -> None:
        for r in range(rounds):
            k = 2 * r + thread  # the two threads' configurations differ in every round
            pin.forwardKinematics(model, shared, q[k])
            lockstep.wait()  # both first calls made: the shared Data holds one of them
            read[thread].append(
                np.array_equal(pin.updateFramePlacement(model, shared, frame).homogeneous, fk[k])
            )
            lockstep.wait()

    threads = [threading.Thread(target=two_calls, args=(t,)) for t in (0, 1)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    # In each round one thread's configuration was overwritten by the other's.
    assert [a and b for a, b in zip(read[0], read[1], strict=True)] == [False] * rounds


def test_without_atomic_calls_every_method_uses_the_per_thread_data(monkeypatch):
    """In a free-threaded Python (no GIL) a Robot has no shared Data: the fast paths
    then compute in the per-thread one (the Data Pinocchio is handed is watched), with
    the same results; with the GIL they compute in the single-call Data."""
    import scara._robot_dynamics
    import scara.model

    robot = Robot()
    monkeypatch.setattr(scara.model, "CALLS_ARE_ATOMIC", False)
    free = Robot()
    handed: list[object] = []

    def watched(real):
        def call(model, data, *args):
            handed.append(data)
            return real(model, data, *args)

        return call

    monkeypatch.setattr(scara.model, "_compute_frame_jacobian", watched(pin.computeFrameJacobian))
    monkeypatch.setattr(scara._robot_dynamics, "_crba", watched(pin.crba))
    monkeypatch.setattr(scara._robot_dynamics, "_rnea", watched(pin.rnea))
    monkeypatch.setattr(scara._robot_dynamics, "_aba", watched(pin.aba))
    q, dq, ddq = np.array([0.3, -0.4, 0.5, 0.2]), np.ones(4), np.arange(4.0)
    for check in (True, False):
        for r, data in ((free, free.data), (robot, robot._single[1])):
            handed.clear()
            np.testing.assert_array_equal(r.jacobian(q, check=check), pin_jacobian(q))
            M, tau = r.mass_matrix(q, check), r.inverse_dynamics(q, dq, ddq, check)
            ddq_aba = r.forward_dynamics(q, dq, tau)
            assert handed == [data] * 4  # each one fast-path call, in that Data
            np.testing.assert_array_equal(
                ddq_aba, pin.aba(free.model, free.model.createData(), q, dq, tau)
            )
            np.testing.assert_array_equal(M, pin.crba(free.model, free.model.createData(), q))
            np.testing.assert_array_equal(
                tau, pin.rnea(free.model, free.model.createData(), q, dq, ddq)
            )
    assert robot._single[1] is not robot.data and free._single[1] is None


def pin_jacobian(q):
    """J_base of the tool by raw Pinocchio, in a Data of its own."""
    robot = _shared_robot()
    model = robot.model
    return pin.computeFrameJacobian(
        model, model.createData(), q, robot.tool_frame_id, pin.LOCAL_WORLD_ALIGNED
    )
