"""tests/warm_python.py: a forked warm interpreter gives what a fresh ``python`` gives.

The docs check and the script tests run their scripts through it, so each case here is
run both ways and compared: output, error output (tracebacks included), exit status,
arguments, working directory, environment and standard input.
"""

from __future__ import annotations

import os
import subprocess
import sys

import pytest
from warm_python import HASH_SEED, warm

SCRIPT = """\
import os, sys
print("argv", sys.argv[1:], "cwd", os.path.basename(os.getcwd()), "path0", sys.path[0] != "")
print("env", os.environ.get("SCARA_WARM_PROBE"), "stdin", sys.stdin.read().strip())
print("to stderr", file=sys.stderr)
def fail(kind):
    if kind == "raise":
        raise KeyError(kind)
    if kind == "exit":
        raise SystemExit(3)
    if kind == "message":
        sys.exit("a message")
fail(sys.argv[1])
"""

CASES = ["raise", "exit", "message", "none"]


def fresh(argv, **kw):
    return subprocess.run(
        [sys.executable, *argv], capture_output=True, text=True, check=False, **kw
    )


@pytest.mark.parametrize("kind", CASES)
def test_a_script_runs_as_in_a_fresh_interpreter(tmp_path, kind):
    script = tmp_path / "probe.py"
    script.write_text(SCRIPT, encoding="utf-8")
    env = {**os.environ, "SCARA_WARM_PROBE": "seen", "PYTHONHASHSEED": HASH_SEED}
    argv = [str(script), kind, "two words"]
    warm_done = warm.run(argv, cwd=tmp_path, env=env, input="typed\n")
    fresh_done = fresh(argv, cwd=tmp_path, env=env, input="typed\n")
    assert (warm_done.stdout, warm_done.stderr, warm_done.returncode) == (
        fresh_done.stdout,
        fresh_done.stderr,
        fresh_done.returncode,
    )
    assert f"argv ['{kind}', 'two words'] cwd {tmp_path.name}" in warm_done.stdout
    assert "env seen stdin typed" in warm_done.stdout
    assert warm_done.returncode == {"raise": 1, "exit": 3, "message": 1, "none": 0}[kind]


@pytest.mark.parametrize(
    "code", ["print(1 + 1)", "import sys; sys.exit(4)", "raise ValueError('x')", "1 / 0"]
)
def test_minus_c_code_runs_as_in_a_fresh_interpreter(code):
    a, b = warm.run(["-c", code]), fresh(["-c", code])
    assert (a.stdout, a.stderr, a.returncode) == (b.stdout, b.stderr, b.returncode)


def test_stderr_joins_stdout_in_order_when_combined():
    code = "import sys\nfor k in range(3):\n print(k, flush=True); print('e', k, file=sys.stderr)"
    done = warm.run(["-c", code], combined=True)
    via_subprocess = subprocess.run(
        [sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True
    )
    assert done.stdout == via_subprocess.stdout == "0\ne 0\n1\ne 1\n2\ne 2\n"
    assert done.stderr == ""


@pytest.mark.parametrize("unbuffered", ["", "1"])
def test_unflushed_output_interleaves_as_in_a_fresh_interpreter(unbuffered):
    """Without flushes the order shows the buffering: stdout in blocks, stderr by line,
    both at once with PYTHONUNBUFFERED (served when the server has the same setting)."""
    code = "import sys\nfor k in range(3):\n print(k); print('e', k, file=sys.stderr)"
    env = {**os.environ, "PYTHONUNBUFFERED": unbuffered}
    done = warm.run(["-c", code], env=env, combined=True)
    via_subprocess = subprocess.run(
        [sys.executable, "-c", code],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        env=env,
    )
    assert done.stdout == via_subprocess.stdout


def test_a_script_over_its_time_is_killed_and_the_server_goes_on():
    with pytest.raises(subprocess.TimeoutExpired):
        warm.run(["-c", "import time; time.sleep(600)"], timeout=0.5)
    # The killed child was reaped (the server answered for it) and the next one runs.
    assert warm.run(["-c", "print('next')"]).stdout == "next\n"


def test_what_a_fork_cannot_be_runs_in_a_real_process():
    """A module (``-m``) and a script that measures its own process (OWN_PROCESS) run as a
    fresh ``python``, with the forked run's result shape (stderr "" when combined)."""
    assert not warm.serves(["-m", "json.tool"], dict(os.environ))
    assert not warm.serves(["scripts/bench_files.py", "--rows", "1"], dict(os.environ))
    assert warm.run([], input="print(6 * 7)").stdout == "42\n"  # bare python: stdin
    for combined in (False, True):
        done = warm.run(["-m", "json.tool"], input='{"a": 1}', combined=combined)
        assert (done.returncode, done.stdout, done.stderr) == (0, '{\n    "a": 1\n}\n', "")


def test_another_start_up_setting_runs_in_a_real_process():
    code = "print(hash('scara'))"
    served = warm.run(["-c", code]).stdout
    seeded = warm.run(["-c", code], env={**os.environ, "PYTHONHASHSEED": "1"}).stdout
    assert seeded == fresh(["-c", code], env={**os.environ, "PYTHONHASHSEED": "1"}).stdout
    assert seeded != served
    here, argv = dict(os.environ), ["-c", "pass"]
    assert warm.serves(argv, {**here, "PYTHONHASHSEED": HASH_SEED})
    assert not warm.serves(argv, {**here, "PYTHONHASHSEED": "1"})
    assert not warm.serves(argv, {**here, "NUMBA_DISABLE_JIT": "1"})
    path = os.environ.get("PYTHONPATH", "")
    other_path = {**os.environ, "PYTHONPATH": f"{path}{os.pathsep}/scara-warm-probe"}
    assert not warm.serves(argv, other_path)
    shown = warm.run(["-c", "import sys; print('/scara-warm-probe' in sys.path)"], env=other_path)
    assert shown.stdout == "True\n"
