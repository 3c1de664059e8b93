"""Latency of one teach-pendant update, from a GUI event to the scene messages queued.

Runs the pendant's viser server in this process (no browser: a browser only adds the
network and its own drawing) and times, per event, with ``time.perf_counter``:

- the pendant state alone (``scara.viz.pendant``): a joint moved (FK, the other
  branch's IK), a target moved (IK of both branches), the readouts (det J_task,
  manipulability, G(q), M ddq + G, the velocity ellipse);
- the whole update through viser's own GUI handles, as a browser's message runs it: a
  joint slider set (``handle.value = ...``), a typed target coordinate, the gizmo
  dragged, each followed by the draw (every link of both arms placed by FK, the
  target, the annulus, the ellipse, the panel's tables) and the flush of the queued
  messages to the websocket;
- side by side, the FK of every link of both arms the server uses (Pinocchio's
  ``framesForwardKinematics`` through ``Robot.frame_poses``) and the one
  ``viser.extras.ViserUrdf`` would use (yourdfpy's ``update_cfg`` + ``get_transform``).

Events alternate between two values, so that every one changes the state. Prints
median, 95th percentile and maximum wall time [ms] (the target is a median under 5 ms),
the median CPU time of this thread, and the machine's load average (on a shared
machine the wall times grow with it, the CPU times much less).

Usage: python scripts/bench_teach.py [--repeats N] [--json FILE]
"""

from __future__ import annotations

import argparse
import io
import json
import os
import platform
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from scara import files
from scara.cli.common import format_table
from scara.params import default_params
from scara.urdf import generate_urdf
from scara.viz.pendant import DEFAULT_TARGET, PendantState
from scara.viz.teach_server import TeachServer

TARGET_MS = 5.0  # [ms] the median an update should stay under


def timed(action: Callable[[int], object], repeats: int) -> tuple[np.ndarray, np.ndarray]:
    """Wall and CPU times [ms] of ``action(k)``, k = 0 .. repeats - 1 (after 5 warm-ups).

    The CPU time is this thread's (``time.thread_time``), where every callback of the
    update runs: unlike the wall time it does not grow while other programs hold the
    cores.
    """
    for k in range(5):
        action(k)
    wall, cpu = np.empty(repeats), np.empty(repeats)
    for k in range(repeats):
        start, start_cpu = time.perf_counter(), time.thread_time()
        action(k)
        wall[k] = (time.perf_counter() - start) * 1e3
        cpu[k] = (time.thread_time() - start_cpu) * 1e3
    return wall, cpu


def cases(ts: TeachServer, state: PendantState) -> list[tuple[str, Callable[[int], object]]]:
    """(name, action(k)) of every timed event."""
    import yourdfpy

    x, y, z, yaw = DEFAULT_TARGET
    alone = PendantState()
    sliders, boxes = ts.controls.sliders, ts.controls.target_inputs
    urdf = yourdfpy.URDF.load(
        io.BytesIO(generate_urdf(default_params()).encode()),
        build_scene_graph=True,
        load_meshes=False,
        build_collision_scene_graph=False,
    )
    q_pair = (alone.q, alone.q_other)

    def yourdfpy_fk(_k: int) -> None:
        for q in q_pair:
            urdf.update_cfg(q)
            for link in urdf.link_map:
                urdf.get_transform(link, "base_link")

    def gizmo(k: int) -> None:
        ts.gizmo.position = (x, y + (0.01 if k % 2 else -0.01), z)
        ts.on_gizmo(ts.gizmo)
        ts.server.flush()

    def slider(k: int) -> None:
        sliders[0].value = 10.0 if k % 2 else -10.0  # [deg]
        ts.server.flush()

    def typed(k: int) -> None:
        boxes[0].value = 290.0 if k % 2 else 310.0  # [mm]
        ts.server.flush()

    return [
        ("state: joint moved (FK + other branch IK)", lambda k: alone.set_joint(0, 0.1 * (k % 2))),
        (
            "state: target moved (IK, both branches)",
            lambda k: alone.set_target(x, y + 0.01 * (k % 2), z, yaw),
        ),
        ("state: readouts", lambda _k: alone.readouts()),
        (
            "FK every link, both arms: Pinocchio (used)",
            lambda _k: [ts.robot.frame_poses(q) for q in q_pair],
        ),
        ("FK every link, both arms: yourdfpy (ViserUrdf)", yourdfpy_fk),
        ("server: draw + flush (no state change)", lambda _k: (ts.render(), ts.server.flush())),
        ("event: joint slider -> scene sent", slider),
        ("event: typed target x -> scene sent", typed),
        ("event: gizmo dragged -> scene sent", gizmo),
    ]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--repeats", type=int, default=2000, help="events a row (default 2000)")
    parser.add_argument("--json", type=Path, help="also write the table as JSON here")
    args = parser.parse_args(argv)
    if args.repeats < 1:
        print("bench_teach: error: --repeats must be at least 1", file=sys.stderr)
        return 2
    state = PendantState()
    rows, payload = [], []
    with TeachServer(state, port=0) as ts:
        for name, action in cases(ts, state):
            t, cpu = timed(action, args.repeats)
            stats = {
                "case": name,
                "median_ms": float(np.median(t)),
                "p95_ms": float(np.percentile(t, 95)),
                "max_ms": float(t.max()),
                "cpu_median_ms": float(np.median(cpu)),
            }
            payload.append(stats)
            keys = ("median_ms", "p95_ms", "max_ms", "cpu_median_ms")
            rows.append([name, *(f"{stats[k]:.3f}" for k in keys)])
        problems = len(ts.problems)
    print(
        f"teach pendant latency, {args.repeats} events a row, "
        f"{platform.processor() or platform.machine()}, Python {platform.python_version()}"
    )
    load = os.getloadavg()[0]
    print(f"load average over the last minute: {load:.1f} on {os.cpu_count()} cores")
    print(format_table(["case", "median [ms]", "p95 [ms]", "max [ms]", "CPU median [ms]"], rows))
    events = [p for p in payload if p["case"].startswith("event:")]
    worst = max(p["median_ms"] for p in events)
    worst_cpu = max(p["cpu_median_ms"] for p in events)
    verdict = "under" if worst < TARGET_MS else "OVER"
    print(  # (the verdict in a cell of its own: a measurement, as the numbers are)
        f"slowest event median {worst:.3f} ms wall ({worst_cpu:.3f} ms CPU)  "
        f"{verdict} the {TARGET_MS:g} ms target"
    )
    if problems:
        print(f"bench_teach: error: {problems} events were refused", file=sys.stderr)
        return 1
    if args.json is not None:
        files.write_text(
            args.json,
            json.dumps(
                {"repeats": args.repeats, "target_ms": TARGET_MS, "cases": payload}, indent=2
            ),
        )

    return 0


if __name__ == "__main__":
    raise SystemExit(main())
