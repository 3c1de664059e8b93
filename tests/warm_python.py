"""Python scripts run in a forked copy of a warm interpreter, for the suite's speed.

A script the suite runs as ``python scripts/x.py ...`` spends 1-2 s of CPU before its
first line of work: the interpreter starts, imports numpy, SciPy, Pinocchio and numba,
and numba sets up its compiler to load the cached kernels. The suite runs some forty
such scripts (the docs check's transcripts and examples, the script tests), so that
start costs about a sixth of its CPU time.

Here one server process per test worker does that once (:data:`PRELOAD`), then forks
a child for each script: the child starts from a copy of the server, sets its working
directory, environment, arguments and standard streams as ``python`` would, and runs
the script as ``__main__`` (``runpy.run_path``) or the ``-c`` code. The server never
runs a test, so a child inherits only the imports, not the state a test left behind.
A script's output and exit status are those of a fresh interpreter; the child's start
is not (which is what no test here checks: tests of the start itself, of signals, of
peak memory or of the installed ``scara`` command run a real process).

Some settings act when an interpreter starts, not when a script runs: the ``PYTHON*``
variables (the hash seed, ``PYTHONPATH``, warnings) and numba's ``NUMBA_*``. The server
runs with ``PYTHONHASHSEED=0`` (what the docs check asks for; any seed is one a fresh
run may draw) and with the suite's others; a request that sets any of them otherwise
runs in a real process instead.
"""

from __future__ import annotations

import io
import json
import os
import select
import signal
import subprocess
import sys
import tempfile
import threading
from pathlib import Path

#: What the server imports before it forks: what nearly every script imports first.
PRELOAD = (
    "numpy",
    "scipy.linalg",
    "scipy.optimize",
    "pinocchio",
    "numba",
    "scara",
    "scara.batch",
    "scara.cli",
)

#: The server's hash seed (``PYTHONHASHSEED``).
HASH_SEED = "0"

#: Scripts that always run in a real process: bench_files.py measures its children's
#: peak memory, which a child forked from the large server would inherit.
OWN_PROCESS = frozenset({"bench_files.py"})

#: Environment variables read when an interpreter starts (``PYTHONPATH``, ``-X`` and
#: warning settings, numba's configuration), not when a script runs.
STARTUP_PREFIXES = ("PYTHON", "NUMBA_")


def _start_numba() -> None:
    """Load one cached kernel: numba sets up its compiler (about 0.6 s) on the first."""
    import numpy as np

    from scara.kernels.closed_forms import first_bad_row

    first_bad_row(np.zeros((1, 4)), 3, 1.0)


def _exit_status(code: object) -> int:
    """The status ``python`` exits with for ``SystemExit(code)``."""
    if code is None:
        return 0
    if isinstance(code, int):
        return code & 0xFF
    print(code, file=sys.stderr)
    return 1


def _print_exception(e: BaseException) -> None:
    """The traceback ``python`` prints, without this module's and runpy's frames."""
    import runpy
    import traceback

    ours = {__file__, runpy.__file__, "<frozen runpy>"}
    tb = e.__traceback__
    while tb is not None and tb.tb_frame.f_code.co_filename in ours:
        tb = tb.tb_next
    traceback.print_exception(type(e), e, tb)


def _output(fd: int, errors: str, line_buffering: bool) -> io.TextIOWrapper:
    """A standard output stream as the interpreter makes it: stderr line-buffered,
    both written through with ``PYTHONUNBUFFERED`` set (``-u``; the server's setting)."""
    raw = io.FileIO(fd, "w", closefd=False)
    if os.environ.get("PYTHONUNBUFFERED"):
        return io.TextIOWrapper(raw, encoding="utf-8", errors=errors, write_through=True)
    return io.TextIOWrapper(
        io.BufferedWriter(raw), encoding="utf-8", errors=errors, line_buffering=line_buffering
    )


def _child(request: dict) -> None:
    """Run one script in this forked process and leave with its status (never returns)."""
    status = 1
    try:
        os.chdir(request["cwd"])
        os.environ.clear()
        os.environ.update(request["env"])
        out = os.open(request["stdout"], os.O_WRONLY)
        fds = {
            0: os.open(request["stdin"], os.O_RDONLY),
            1: out,
            # Combined: one open file, one offset, as stderr=subprocess.STDOUT shares it.
            2: os.open(request["stderr"], os.O_WRONLY) if request["stderr"] else out,
        }
        for target, fd in fds.items():
            os.dup2(fd, target)
        sys.stdin = sys.__stdin__ = open(0, encoding="utf-8", closefd=False)
        sys.stdout = sys.__stdout__ = _output(1, "strict", line_buffering=False)
        sys.stderr = sys.__stderr__ = _output(2, "backslashreplace", line_buffering=True)
        signal.signal(signal.SIGINT, signal.default_int_handler)
        argv = request["argv"]
        status = 0
        try:
            if argv[0] == "-c":
                sys.argv = ["-c", *argv[2:]]
                sys.path[0] = ""
                exec(compile(argv[1], "<string>", "exec"), {"__name__": "__main__"})
            else:
                import runpy

                sys.argv = list(argv)
                sys.path[0] = str(Path(argv[0]).resolve().parent)
                runpy.run_path(argv[0], run_name="__main__")
        except SystemExit as e:
            status = _exit_status(e.code)
        except BaseException as e:  # what the interpreter prints for an uncaught exception
            _print_exception(e)
            status = 1
        for stream in (sys.stdout, sys.stderr):
            try:
                stream.flush()
            except (OSError, ValueError):
                pass
    except BaseException:  # the child's own set-up failed: say so where stderr now goes
        import traceback

        os.write(2, ("warm_python: " + traceback.format_exc()).encode("utf-8", "replace"))
        status = 1
    finally:
        os._exit(status)


def serve() -> None:
    """The server: read one JSON request a line, fork, report the child's pid, then its status."""
    import importlib

    for name in PRELOAD:
        importlib.import_module(name)
    _start_numba()
    answers = sys.stdout
    for line in sys.stdin:
        request = json.loads(line)
        pid = os.fork()
        if pid == 0:
            _child(request)
        print(json.dumps({"pid": pid}), file=answers, flush=True)
        _, wait_status = os.waitpid(pid, 0)
        status = os.waitstatus_to_exitcode(wait_status)
        print(json.dumps({"status": status}), file=answers, flush=True)


class WarmPython:
    """The client of one server (started on first use, one per process and thread-safe)."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._server: subprocess.Popen[str] | None = None
        self._env: dict[str, str] = {}
        self._pending = b""

    def _started(self) -> subprocess.Popen[str]:
        if self._server is None or self._server.poll() is not None:
            self._env = {**os.environ, "PYTHONHASHSEED": HASH_SEED}
            self._server = subprocess.Popen(
                [sys.executable, __file__],
                stdin=subprocess.PIPE,
                stdout=subprocess.PIPE,
                env=self._env,
                text=True,
            )
            self._pending = b""
        return self._server

    def _answer(self, timeout: float | None) -> dict:
        """The server's next answer line (read from the pipe itself: no buffer hides one)."""
        assert self._server is not None and self._server.stdout is not None
        fd = self._server.stdout.fileno()
        while b"\n" not in self._pending:
            ready, _, _ = select.select([fd], [], [], timeout)
            if not ready:
                raise subprocess.TimeoutExpired("warm python", timeout or 0)
            chunk = os.read(fd, 4096)
            if not chunk:
                raise RuntimeError("the warm python server ended (its stderr says why)")
            self._pending += chunk
        line, self._pending = self._pending.split(b"\n", 1)
        return json.loads(line)

    def serves(self, argv: list[str], env: dict[str, str]) -> bool:
        """Whether ``python ARGV`` with this environment may run forked: a script (not one
        of :data:`OWN_PROCESS`) or ``-c`` code, and the server's start-up settings."""
        if not argv or (
            argv[0] != "-c" and (not argv[0].endswith(".py") or Path(argv[0]).name in OWN_PROCESS)
        ):
            return False  # (bare ``python`` reads its program from stdin: a real one too)
        with self._lock:
            self._started()

        def at_start(variables: dict[str, str]) -> dict[str, str]:
            return {
                k: v
                for k, v in variables.items()
                if k.startswith(STARTUP_PREFIXES) and k != "PYTHONHASHSEED"
            }

        seed = env.get("PYTHONHASHSEED", HASH_SEED)
        return seed == HASH_SEED and at_start(env) == at_start(self._env)

    def run(
        self,
        argv: list[str],
        *,
        cwd: str | Path | None = None,
        env: dict[str, str] | None = None,
        input: str | None = None,
        combined: bool = False,
        timeout: float = 600,
    ) -> subprocess.CompletedProcess[str]:
        """``python ARGV``, forked when :meth:`serves` allows it.

        Like ``subprocess.run([sys.executable, *argv], capture_output=True, text=True)``
        (with ``combined``, stderr into stdout as ``stderr=subprocess.STDOUT``); a
        request the server cannot serve runs that way.

        Raises:
            subprocess.TimeoutExpired: The script ran longer than ``timeout`` [s] (it is
                killed).
        """
        env = dict(os.environ if env is None else env)
        cwd = str(cwd if cwd is not None else os.getcwd())
        if not self.serves(argv, env):
            done = subprocess.run(
                [sys.executable, *argv],
                cwd=cwd,
                env=env,
                input=input,
                stdout=subprocess.PIPE,
                stderr=subprocess.STDOUT if combined else subprocess.PIPE,
                text=True,
                timeout=timeout,
                check=False,
            )
            done.stderr = done.stderr or ""  # (None when combined), as the forked run's
            return done
        with self._lock, tempfile.TemporaryDirectory(prefix="scara-warm-") as tmp:
            files = {name: Path(tmp, name) for name in ("stdin", "stdout", "stderr")}
            files["stdin"].write_text(input or "", encoding="utf-8")
            files["stdout"].touch()
            files["stderr"].touch()
            request = {
                "argv": argv,
                "cwd": cwd,
                "env": env,
                "stdin": str(files["stdin"]),
                "stdout": str(files["stdout"]),
                "stderr": None if combined else str(files["stderr"]),
            }
            server = self._started()
            assert server.stdin is not None
            try:
                server.stdin.write(json.dumps(request) + "\n")
                server.stdin.flush()
                pid = self._answer(None)["pid"]
                try:
                    status = self._answer(timeout)["status"]
                except subprocess.TimeoutExpired:
                    os.kill(pid, signal.SIGKILL)  # not reaped yet: the server waits for it
                    self._answer(None)
                    raise subprocess.TimeoutExpired(argv, timeout) from None
            except subprocess.TimeoutExpired:
                raise
            except BaseException:
                # Interrupted mid-exchange (Ctrl-C, a broken pipe): the answers would be
                # out of step, so the next request starts a new server.
                server.kill()
                server.wait()
                raise
            out = files["stdout"].read_text(encoding="utf-8")
            err = "" if combined else files["stderr"].read_text(encoding="utf-8")
        return subprocess.CompletedProcess([sys.executable, *argv], status, out, err)


#: This process's client.
warm = WarmPython()


if __name__ == "__main__":
    serve()
