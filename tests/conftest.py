"""Shared fixtures and the hypothesis profile of the test suite."""

from __future__ import annotations

import io
import os
import signal

import pytest
from hypothesis import HealthCheck, settings

from scara.kinematics.closed_form import default_geometry
from scara.model import Robot
from scara.params import default_params, default_params_path

# One BLAS thread a process: make test runs one xdist worker a core, each spawned after
# this module sets the variables (a test's own subprocess inherits them too), and
# OpenBLAS's threads on top of them fight for the cores: a least-squares fit of the
# identification's 7840 x 22 regressor took 128 ms with two threads on a loaded 2-core
# machine, 8 ms with one (the identification tests' CPU time halved, 30 s to 14 s).
# Only the thread count changes, not a result beyond float64 rounding. (A run without
# xdist has imported numpy already: it keeps the machine's default.)
for _variable in ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_variable, "1")

# The Ctrl-C tests send SIGINT to a child process. A suite started in the background of
# a non-interactive shell (`make test &`, some CI runners) inherits SIGINT ignored, and
# so would each child: Python then installs no KeyboardInterrupt handler and the signal
# does nothing. Ignored here means a Python handler instead, which an exec resets to the
# default: the children start as from a terminal.
if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)

# Reproducible property tests: the same examples on every run and every machine.
settings.register_profile(
    "scara",
    derandomize=True,
    deadline=None,
    max_examples=300,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.load_profile("scara")


@pytest.fixture(scope="session")
def params():
    return default_params()


@pytest.fixture(scope="session")
def geometry():
    return default_geometry()


@pytest.fixture(scope="session")
def robot():
    return Robot()


@pytest.fixture(scope="session")
def stiff_file(tmp_path_factory):
    """The packaged file without the gears' stiffness (every joint stiff)."""
    text = default_params_path().read_text(encoding="utf-8")
    lines = [ln for ln in text.splitlines() if not ln.startswith("stiffness = {")]
    assert len(lines) == len(text.splitlines()) - 2  # the two harmonic gears'
    path = tmp_path_factory.mktemp("params") / "stiff.toml"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


@pytest.fixture(scope="session")
def yourdf(params):
    """The generated URDF as parsed by yourdfpy, the second URDF parser."""
    import yourdfpy

    from scara.urdf import generate_urdf

    return yourdfpy.URDF.load(
        io.BytesIO(generate_urdf(params).encode()),
        load_meshes=False,
        build_collision_scene_graph=False,
    )


def pytest_configure(config):
    if config.pluginmanager.hasplugin("xdist"):
        config.pluginmanager.register(_FuzzCountsOfWorkers(), "scara-fuzz-counts")
        if config.getoption("numprocesses") and not hasattr(config, "workerinput"):
            _warm_numba_cache()


def _warm_numba_cache():
    """On the controller of a parallel run, before the workers start: the numba kernels
    compiled into their cache once (tests/warm_numba.py), by two processes at once."""
    import subprocess
    import sys
    from pathlib import Path

    script = Path(__file__).with_name("warm_numba.py")
    from warm_numba import PROCESSES

    runs = [subprocess.Popen([sys.executable, str(script), *parts]) for parts in PROCESSES]
    for run in runs:
        run.wait()


class _FuzzCountsOfWorkers:
    """Under pytest-xdist the fuzz tests run in worker processes: each worker hands its
    counts to the controller when it ends, which adds them up for the summary."""

    @pytest.hookimpl
    def pytest_sessionfinish(self, session):
        output = getattr(session.config, "workeroutput", None)
        if output is not None:  # on a worker
            from fuzzing import BAD, CASES

            output["fuzz_cases"], output["fuzz_bad"] = dict(CASES), dict(BAD)

    @pytest.hookimpl
    def pytest_testnodedown(self, node, error):
        from fuzzing import BAD, CASES

        output = getattr(node, "workeroutput", {})
        CASES.update(output.get("fuzz_cases", {}))
        BAD.update(output.get("fuzz_bad", {}))


def machine_cpu_seconds() -> dict[str, float] | None:
    """The machine's CPU time since boot, every process [core-s], from Linux's
    /proc/stat: ``work`` (user, nice, system, interrupts), ``idle`` (idle, I/O wait) and
    ``steal`` (time a virtual machine's hypervisor gave to others while this machine
    had work for its cores); None where there is no /proc/stat."""
    try:
        with open("/proc/stat", encoding="ascii") as f:
            fields = f.readline().split()
        ticks = os.sysconf("SC_CLK_TCK")
        user, nice, system, idle, iowait, irq, softirq, steal = (
            int(v) / ticks for v in fields[1:9]
        )
    except (OSError, ValueError):
        return None
    return {"work": user + nice + system + irq + softirq, "idle": idle + iowait, "steal": steal}


#: The machine's CPU times when the session started (on the controller of a parallel run).
_CPU_AT_START = pytest.StashKey[dict[str, float] | None]()


@pytest.hookimpl(tryfirst=True)
def pytest_sessionstart(session):
    session.config.stash[_CPU_AT_START] = machine_cpu_seconds()


def pytest_terminal_summary(terminalreporter, config):
    """The fuzz suite's count of generated cases (tests/fuzzing.py), when it ran; and
    the machine's CPU time over the session (what pytest's wall time can be read
    against: on a shared virtual machine the hypervisor may take a large share)."""
    start, end = config.stash.get(_CPU_AT_START, None), machine_cpu_seconds()
    if start is not None and end is not None:
        used = {k: end[k] - start[k] for k in end}
        terminalreporter.write_line(
            f"machine CPU over the session (every process, /proc/stat): {used['work']:.0f} "
            f"core-s of work, {used['idle']:.0f} idle, {used['steal']:.0f} taken by the "
            "hypervisor (steal)"
        )
    from fuzzing import BAD, CASES

    if CASES:
        total, bad = sum(CASES.values()), sum(BAD.values())
        parts = ", ".join(f"{name} {n} ({BAD[name]} bad)" for name, n in sorted(CASES.items()))
        terminalreporter.write_line(
            f"fuzz suite: {total:,} generated cases, {bad:,} of them bad input ({parts})"
        )
