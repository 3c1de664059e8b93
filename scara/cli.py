"""scara: the 3RP SCARA of the course report, from the command line.

Lengths are in millimetres and angles in radians (the report's units) unless --deg is
given; --json prints machine-readable output that states its units. Errors in the
input print one line on stderr and exit with status 2.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, NoReturn

import numpy as np

from scara.errors import ParameterError, ScaraError
from scara.params import MM_PER_M, RobotParams, default_params, load_params

#: argparse's own test for "is this a negative number, not an option" misses -1e-3,
#: -inf and -nan; this one lets them through as values (which are then checked).
_NEGATIVE_NUMBER = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$|^-(inf|infinity|nan)$",
                              re.IGNORECASE)


class UsageError(ScaraError):
    """A command-line argument is malformed (not a number, wrong count, ...)."""


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line on stderr and exit status 2."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = _NEGATIVE_NUMBER

    def error(self, message: str) -> NoReturn:
        sys.stderr.write(f"{self.prog}: error: {message}\n")
        raise SystemExit(2)


# ------------------------------------------------------------------ input and output


def parse_number(name: str, text: str) -> float:
    """A finite float from a command-line word.

    Raises:
        UsageError: Not a number, or NaN or infinite.
    """
    try:
        value = float(text)
    except ValueError:
        raise UsageError(f"{name}: {text!r} is not a number") from None
    if not math.isfinite(value):
        raise UsageError(f"{name}: {text!r} is not a finite number")
    return value


def parse_numbers(names: Sequence[str], words: Sequence[str]) -> list[float]:
    """Parse one number a name.

    Raises:
        UsageError: Wrong count, or a word is not a finite number.
    """
    if len(words) != len(names):
        raise UsageError(f"expected {len(names)} numbers ({' '.join(names)}), got {len(words)}")
    return [parse_number(n, w) for n, w in zip(names, words, strict=True)]


def angle_unit(args: argparse.Namespace) -> str:
    """``"deg"`` or ``"rad"``, the unit of angles on this command line."""
    return "deg" if getattr(args, "deg", False) else "rad"


def angle_in(args: argparse.Namespace, value: float) -> float:
    """A command-line angle [rad or deg] in rad."""
    return math.radians(value) if getattr(args, "deg", False) else value


def angle_out(args: argparse.Namespace, value: float) -> float:
    """An angle [rad] in the command line's unit."""
    return math.degrees(value) if getattr(args, "deg", False) else value


def q_in(args: argparse.Namespace, params: RobotParams, values: Sequence[float]) -> np.ndarray:
    """Command-line joint values (rad or deg, mm) as SI (rad, m)."""
    return np.array([v / MM_PER_M if j.type == "prismatic" else angle_in(args, v)
                     for j, v in zip(params.moving_joints, values, strict=True)])


def q_out(args: argparse.Namespace, params: RobotParams, q: Sequence[float] | np.ndarray
          ) -> list[float]:
    """SI joint values (rad, m) in the command line's units (rad or deg, mm)."""
    return [float(v) * MM_PER_M if j.type == "prismatic" else angle_out(args, float(v))
            for j, v in zip(params.moving_joints, q, strict=True)]


def q_units(args: argparse.Namespace, params: RobotParams) -> list[str]:
    """The command line's unit of each joint value."""
    return ["mm" if j.type == "prismatic" else angle_unit(args) for j in params.moving_joints]


def _integer(lower: int, upper: int | None = None, what: str = "") -> Callable[[str], int]:
    """An argparse type: an integer in [lower, upper] (upper None: no bound)."""
    span = what or (f"in {lower}..{upper}" if upper is not None else f">= {lower}")

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
        if value < lower or (upper is not None and value > upper):
            raise argparse.ArgumentTypeError(f"{value} is not {span}")
        return value

    return parse


#: --precision (decimals of the text output), --port (a TCP port), counts (>= 1).
_precision = _integer(0, 15)
_port = _integer(1, 65535, "a TCP port (1..65535)")
_count = _integer(1, None, "a positive integer")


def _positive(text: str) -> float:
    """Parse a positive finite number (argparse type)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not (math.isfinite(value) and value > 0.0):
        raise argparse.ArgumentTypeError(f"{text!r} is not a positive finite number")
    return value


def format_matrix(matrix: np.ndarray, precision: int) -> str:
    """Rows of numbers, right-aligned in columns, with ``precision`` decimals."""
    cells = [[f"{v + 0.0:.{precision}f}" for v in row] for row in np.atleast_2d(matrix)]
    width = max(len(c) for row in cells for c in row)
    return "\n".join("  " + "  ".join(c.rjust(width) for c in row) for row in cells)


def format_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    """A plain-text table, columns left-aligned."""
    widths = [max(len(str(r[k])) for r in [header, *rows]) for k in range(len(header))]
    lines = ["  ".join(str(c).ljust(w) for c, w in zip(r, widths, strict=True)).rstrip()
             for r in [header, *rows]]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


def pose_mm(T_base_tool: np.ndarray) -> np.ndarray:
    """A (4, 4) pose [m] with its translation in mm."""
    T = np.array(T_base_tool, dtype=float)
    T[:3, 3] *= MM_PER_M
    return T


def warn(args: argparse.Namespace, message: str) -> None:
    """One warning line on stderr."""
    sys.stderr.write(f"scara {args.command}: warning: {message}\n")


def emit_json(payload: dict[str, Any]) -> None:
    """Print JSON output (floats at full precision)."""
    print(json.dumps(payload, indent=2))


def load(args: argparse.Namespace) -> RobotParams:
    """The parameter file named by --params, or the packaged one."""
    return load_params(args.params) if args.params else default_params()


# ------------------------------------------------------------------ commands


def _add_info(sub: Any, parents: dict[str, argparse.ArgumentParser]) -> None:
    p = sub.add_parser("info", parents=[parents["params"], parents["deg"]],
                       help="print the DH table and the inertial table",
                       description="Print the DH table (like the toolbox display of the "
                       "report's Figure 5) and the inertial table, with units.")
    p.set_defaults(func=_run_info)


def _run_info(args: argparse.Namespace) -> int:
    params = load(args)
    au = angle_unit(args)
    kinds = "".join(j.type[0].upper() for j in params.moving_joints)
    print(f"{params.title}:: {params.nq} axis, {kinds}, {params.convention} DH "
          f"({'Craig' if params.convention == 'modified' else 'Denavit-Hartenberg'}), "
          f"from {params.path}")
    sub = "{i-1}" if params.convention == "modified" else "{i}"
    header = ["j", "joint", "type", "theta (" + au + ")", "d (mm)", f"a_{sub} (mm)",
              f"alpha_{sub} ({au})", "limits"]
    rows = []
    k = 0
    for i, j in enumerate(params.joints, start=1):
        theta = f"{angle_out(args, j.theta):.4g}"
        d = f"{j.d * MM_PER_M:.4g}"
        if j.type == "revolute":
            k += 1
            theta = f"q{k}" + (f" + {theta}" if j.theta else "")
        elif j.type == "prismatic":
            k += 1
            d = f"q{k}" + (f" + {d}" if j.d else "")
        if j.type == "fixed":
            limits = "fixed"
        elif j.type == "prismatic":
            limits = f"[{j.lower * MM_PER_M:.6g}, {j.upper * MM_PER_M:.6g}] mm"
        else:
            limits = f"[{angle_out(args, j.lower):.6g}, {angle_out(args, j.upper):.6g}] {au}"
        rows.append([str(i), j.name, j.type, theta, d, f"{j.a * MM_PER_M:.6g}",
                     f"{angle_out(args, j.alpha):.6g}", limits])
    print(format_table(header, rows))
    print()
    if not params.has_inertials:
        print("no inertial table in this parameter file")
        return 0
    print("Inertial table (centre of mass in the link's own frame; inertia about the centre "
          "of mass, link axes):")
    rows = []
    for link in params.links:
        inertial = link.inertial
        assert inertial is not None  # has_inertials checked it
        com = ", ".join(f"{v * MM_PER_M:.6g}" for v in inertial.com)
        moments = ", ".join(f"{v * 1e6:.6g}" for v in inertial.inertia[:3])
        products = ", ".join(f"{v * 1e6:.6g}" for v in inertial.inertia[3:])
        rows.append([link.name, link.colour, f"{inertial.mass:.6g}", f"({com})",
                     f"({moments})", f"({products})"])
    print(format_table(["link", "colour", "mass (kg)", "com (mm)",
                        "Ixx, Iyy, Izz (kg mm^2)", "Ixy, Ixz, Iyz (kg mm^2)"], rows))
    gx, gy, gz = params.gravity
    print(f"\ngravity: ({gx:g}, {gy:g}, {gz:g}) m/s^2 in base axes; tool frame "
          f"{params.tool_frame!r} at DH frame {{{len(params.joints)}}}")
    return 0


def _add_fk(sub: Any, parents: dict[str, argparse.ArgumentParser]) -> None:
    p = sub.add_parser("fk", parents=[parents["params"], parents["deg"], parents["out"],
                                      parents["backend"], parents["strict"]],
                       help="forward kinematics: T_base_tool of a configuration",
                       description="Print the pose of the tool frame {4} in the base frame "
                       "(translation in mm), like the report's Table 3.")
    p.add_argument("q", nargs="*", metavar="Q",
                   help="THETA1 THETA2 THETA3 (rad, or deg with --deg) D4 (mm)")
    _add_file_options(p, "q: theta1_rad,theta2_rad,theta3_rad,d4_mm (NPY (N, 4))",
                      "T_base_tool row by row, T00..T33 with T03_mm,T13_mm,T23_mm, then "
                      "within_limits,status (NPY (N, 4, 4))")
    p.set_defaults(func=_run_fk)


def _run_fk(args: argparse.Namespace) -> int:
    params = load(args)
    if _batch_mode(args, Q=bool(args.q)):
        from scara.batch_jobs import fk_job

        return _run_batch(args, fk_job(params, args.backend, args.deg))
    names = [j.name for j in params.moving_joints]
    q = q_in(args, params, parse_numbers(names, args.q))
    from scara.model import Robot

    robot = Robot(params)
    violations = robot.limit_violations(q)
    for v in violations:
        if args.strict:
            raise _cli_limit_error(args, params, v)
        warn(args, _limit_message(args, params, v))
    if args.backend == "pinocchio":
        T = robot.tool_pose(q)
    else:
        from scara.kinematics import forward_kinematics, scara_geometry

        T = forward_kinematics(q, scara_geometry(params))
    yaw = math.atan2(T[1, 0], T[0, 0])
    if args.json:
        emit_json({
            "units": {"length": "mm", "angle": angle_unit(args)},
            "backend": args.backend,
            "q": q_out(args, params, q),
            "q_units": q_units(args, params),
            "T_base_tool": pose_mm(T).tolist(),
            "position": (T[:3, 3] * MM_PER_M).tolist(),
            "yaw": angle_out(args, yaw),
            "within_limits": not violations,
        })
        return 0
    shown = ", ".join(f"{v:.{args.precision}f} {u}" for v, u in
                      zip(q_out(args, params, q), q_units(args, params), strict=True))
    print(f"T_base_tool (translation in mm) at q = ({shown}), {args.backend}:")
    print(format_matrix(pose_mm(T), args.precision))
    x, y, z = T[:3, 3] * MM_PER_M
    p = args.precision
    print(f"position: x = {x:.{p}f} mm, y = {y:.{p}f} mm, z = {z:.{p}f} mm; "
          f"yaw = {angle_out(args, yaw):.{p}f} {angle_unit(args)}")
    return 0


def _add_ik(sub: Any, parents: dict[str, argparse.ArgumentParser]) -> None:
    p = sub.add_parser("ik", parents=[parents["params"], parents["deg"], parents["out"],
                                      parents["backend"], parents["strict"]],
                       help="inverse kinematics: both elbow branches of a target",
                       description="Print both analytic IK solutions of a target pose, like "
                       "the report's Table 4, each labelled and flagged for joint limits and "
                       "singularity. The target is X Y Z (mm) YAW (rad, or deg), the yaw "
                       "being the heading of the tool x axis about base +z, or --matrix with "
                       "the 16 numbers of T_base_tool row by row (translation in mm). "
                       "--backend chooses the FK that checks each solution.")
    p.add_argument("target", nargs="*", metavar="X", help="X Y Z (mm) YAW (rad or deg)")
    p.add_argument("--matrix", nargs=16, metavar="T", help="T_base_tool, 16 numbers row by row")
    _add_ik_numerical_options(p)  # issue 3: --method newton|pinv|dls, --q0, ...
    _add_file_options(p, "x_mm,y_mm,z_mm,yaw_rad (NPY (N, 4)), or T00..T33 as scara fk "
                      "writes them (NPY (N, 4, 4))",
                      "both branches, sol1_theta1_rad..sol1_d4_mm (theta2 >= 0), "
                      "sol2_theta1_rad..sol2_d4_mm (theta2 < 0), then reachable,singular,"
                      "sol1_within_limits,sol2_within_limits,status (NPY (N, 2, 4)); "
                      "--strict also enforces the joint-4 range")
    p.set_defaults(func=_run_ik)


def _run_ik(args: argparse.Namespace) -> int:
    params = load(args)
    from scara.kinematics import (
        forward_kinematics,
        inverse_kinematics,
        matrix_from_pose,
        scara_geometry,
    )
    from scara.model import Robot

    if _batch_mode(args, X=bool(args.target), **{"--matrix": args.matrix is not None,
                                                 "--q0": args.q0 is not None,
                                                 f"--method {args.method}":
                                                 args.method != "analytic"}):
        from scara.batch_jobs import ik_job

        return _run_batch(args, ik_job(params, args.backend, args.deg, strict=args.strict))
    geometry = scara_geometry(params)
    if args.matrix is not None:
        if args.target:
            raise UsageError("give either X Y Z YAW or --matrix, not both")
        names = [f"T[{r}][{c}]" for r in range(4) for c in range(4)]
        T = np.array(parse_numbers(names, args.matrix)).reshape(4, 4)
        T[:3, 3] /= MM_PER_M
        target: np.ndarray = T
    else:
        x, y, z, yaw = parse_numbers(["x", "y", "z", "yaw"], args.target)
        target = np.array([x / MM_PER_M, y / MM_PER_M, z / MM_PER_M, angle_in(args, yaw)])
    if args.method != "analytic":  # issue 3
        return _run_ik_numerical(args, params, target)
    if args.q0 is not None:
        raise UsageError("--q0 is the initial guess of --method newton, pinv or dls")
    d4_range = geometry.d4_limits if args.strict else None
    solutions = inverse_kinematics(target, geometry, d4_range=d4_range)
    T_target = matrix_from_pose(target) if target.shape == (4,) else target
    robot = Robot(params) if args.backend == "pinocchio" else None
    rows = []
    for sol in solutions:
        T = robot.tool_pose(sol.q) if robot else forward_kinematics(sol.q, geometry)
        rows.append((sol, float(np.linalg.norm(T[:3, 3] - T_target[:3, 3])) * MM_PER_M,
                     float(np.max(np.abs(T[:3, :3] - T_target[:3, :3])))))
    if args.strict:
        rows = [r for r in rows if r[0].within_limits]
        if not rows:
            raise UsageError("no solution within the joint limits: " + "; ".join(
                f"solution {k + 1} violates {', '.join(s.violations)}"
                for k, s in enumerate(solutions)))
    for k, (sol, _, _) in enumerate(rows, start=1):
        if sol.violations:
            warn(args, f"solution {k} ({_short_label(sol)}) is outside the limits of "
                 f"{', '.join(sol.violations)}")
    if args.json:
        emit_json({
            "units": {"length": "mm", "angle": angle_unit(args)},
            "target": {"T_base_tool": pose_mm(T_target).tolist()},
            "check_backend": args.backend,
            "solutions": [{
                "branch": sol.branch, "label": sol.label,
                "q": q_out(args, params, sol.q), "q_units": q_units(args, params),
                "singular": sol.singular, "within_limits": sol.within_limits,
                "violations": list(sol.violations),
                "position_error_mm": perr, "rotation_error": rerr,
            } for sol, perr, rerr in rows],
        })
        return 0
    p = args.precision
    x, y, z = T_target[:3, 3] * MM_PER_M
    yaw = math.atan2(T_target[1, 0], T_target[0, 0])
    au = angle_unit(args)
    print(f"target: x = {x:.{p}f} mm, y = {y:.{p}f} mm, z = {z:.{p}f} mm, "
          f"yaw = {angle_out(args, yaw):.{p}f} {au}")
    header = ["solution", *(f"{j.name} ({u})" for j, u in
                            zip(params.moving_joints, q_units(args, params), strict=True)),
              "branch", "flags"]
    table = []
    for k, (sol, _, _) in enumerate(rows, start=1):
        flags = ["singular" if sol.singular else "",
                 f"outside limits: {', '.join(sol.violations)}" if sol.violations else ""]
        table.append([str(k), *(f"{v:.{p}f}" for v in q_out(args, params, sol.q)),
                      _short_label(sol), "; ".join(f for f in flags if f) or "ok"])
    print(format_table(header, table))
    worst = max(r[1] for r in rows)
    print(f"check: max |FK(q) - target| = {worst:.2e} mm ({args.backend} FK)")
    return 0


def _short_label(sol: Any) -> str:
    if sol.singular:
        return "singular"
    return "theta2 >= 0" if sol.branch > 0 else "theta2 < 0"


def _limit_message(args: argparse.Namespace, params: RobotParams, error: Any) -> str:
    if error.unit == "m":
        value, lo, hi, unit = (error.value * MM_PER_M, error.lower * MM_PER_M,
                               error.upper * MM_PER_M, "mm")
    else:
        value, lo, hi, unit = (angle_out(args, error.value), angle_out(args, error.lower),
                               angle_out(args, error.upper), angle_unit(args))
    return f"{error.joint} = {value:.6g} {unit} is outside its limits [{lo:.6g}, {hi:.6g}] {unit}"


def _cli_limit_error(args: argparse.Namespace, params: RobotParams, error: Any) -> UsageError:
    return UsageError(_limit_message(args, params, error) + " (--strict)")


def _add_urdf(sub: Any, parents: dict[str, argparse.ArgumentParser]) -> None:
    p = sub.add_parser("urdf", parents=[parents["params"]],
                       help="generate the URDF from the parameter file",
                       description="Write the URDF generated from the DH and inertial "
                       "tables (either DH convention) to --out, or to standard output.")
    p.add_argument("--out", type=Path, help="output file (default: standard output)")
    p.set_defaults(func=_run_urdf)


def _run_urdf(args: argparse.Namespace) -> int:
    from scara.urdf import generate_urdf

    text = generate_urdf(load(args))
    if args.out is None:
        sys.stdout.write(text)
        return 0
    try:
        args.out.write_text(text, encoding="utf-8")
    except OSError as e:
        raise UsageError(f"cannot write {args.out}: {e.strerror or e}") from e
    print(f"wrote {args.out}")
    return 0


def _add_view(sub: Any, parents: dict[str, argparse.ArgumentParser]) -> None:
    p = sub.add_parser("view", parents=[parents["params"], parents["deg"]],
                       help="3D viewer: both elbow branches of a target, in the browser",
                       description="Show both IK branches of a target X Y Z (mm) YAW (rad, "
                       "or deg) in Meshcat: solution 1 (theta2 >= 0) solid, solution 2 "
                       "(theta2 < 0) ghosted, each labelled; the target triad, the "
                       "reachable annulus at the tool height and the joint-4 stroke. "
                       "--q shows one configuration instead. Without --html it serves "
                       "the scene live (printing the URL) until Ctrl-C; with --html it "
                       "writes a self-contained static page and exits.")
    p.add_argument("target", nargs="*", metavar="X", help="X Y Z (mm) YAW (rad or deg)")
    p.add_argument("--q", nargs=4, metavar="Q", dest="config",
                   help="one configuration: THETA1 THETA2 THETA3 (rad or deg) D4 (mm)")
    p.add_argument("--html", type=Path, metavar="FILE",
                   help="write meshcat's static page to FILE (opens offline) and exit")
    p.add_argument("--port", type=_port, metavar="N",
                   help="web port of the live viewer (default: the first free from 7000)")
    p.add_argument("--animate", action="store_true",
                   help="move an arm between the two branches (looping; Ctrl-C stops)")
    p.add_argument("--no-open", action="store_true",
                   help="do not open the live viewer in a browser")
    p.set_defaults(func=_run_view)


def _run_view(args: argparse.Namespace) -> int:
    params = load(args)
    from scara import viewer

    unit = angle_unit(args)
    if args.config is not None:
        if args.target:
            raise UsageError("give either X Y Z YAW or --q, not both")
        names = [j.name for j in params.moving_joints]
        q = q_in(args, params, parse_numbers(names, args.config))
        from scara.model import Robot

        for v in Robot(params).limit_violations(q):
            warn(args, _limit_message(args, params, v))
        scene = viewer.configuration_scene(q, params, angle_unit=unit)
    else:
        x, y, z, yaw = parse_numbers(["x", "y", "z", "yaw"], args.target)
        target = np.array([x / MM_PER_M, y / MM_PER_M, z / MM_PER_M, angle_in(args, yaw)])
        scene = viewer.branch_scene(target, params, angle_unit=unit)
        for k, arm in enumerate(scene.arms, start=1):
            outside = [j.name for j, v in zip(params.moving_joints, arm.q, strict=True)
                       if not j.lower <= v <= j.upper]
            if outside:
                warn(args, f"solution {k} is outside the limits of {', '.join(outside)}")
    if args.html is not None:
        if args.port is not None or args.no_open:
            raise UsageError("--port and --no-open are for the live viewer, not --html")
        path = viewer.write_html(scene, args.html, animate=args.animate)
        print(f"wrote {path} (a self-contained page: open it in a browser, no server needed)")
        return 0
    viewer.serve(scene, port=args.port, open_browser=not args.no_open, animate=args.animate)
    return 0


# ------------------------------------------------------------------ issue 3: numerical IK,
# Jacobians, workspace


def _add_ik_numerical_options(p: argparse.ArgumentParser) -> None:
    from scara.numerical_ik import DEFAULT_MAX_ITERATIONS, DEFAULT_TOL_POSITION, DEFAULT_TOL_YAW

    group = p.add_argument_group(
        "numerical IK (report 6.4)",
        "--method newton|pinv|dls solves numerically on Pinocchio's FK and Jacobian from "
        "--q0 and prints one solution, the analytic branch it equals and the residual per "
        "step. Joint limits: --strict clamps every iterate onto them; otherwise only the "
        "revolute angles are wrapped and a solution outside the limits is flagged. Exit "
        "status 1 when it does not converge.")
    group.add_argument("--method", choices=("analytic", "newton", "pinv", "dls"),
                       default="analytic",
                       help="analytic (both branches, default), newton (Newton-Raphson), "
                       "pinv (pseudo-inverse, Gauss-Newton), dls (damped least squares)")
    group.add_argument("--q0", nargs=4, metavar="Q",
                       help="initial guess THETA1 THETA2 THETA3 (rad or deg) D4 (mm); "
                       "default 0 0 0 0 (the report's)")
    group.add_argument("--tol-position", type=_positive, default=DEFAULT_TOL_POSITION * MM_PER_M,
                       metavar="MM", help="position tolerance in mm (default "
                       f"{DEFAULT_TOL_POSITION * MM_PER_M:g})")
    group.add_argument("--tol-yaw", type=_positive, default=DEFAULT_TOL_YAW, metavar="RAD",
                       help=f"yaw tolerance in rad (default {DEFAULT_TOL_YAW:g})")
    group.add_argument("--max-iterations", type=_count, default=DEFAULT_MAX_ITERATIONS,
                       metavar="N", help=f"iteration cap (default {DEFAULT_MAX_ITERATIONS})")
    group.add_argument("--position-weight", type=_positive, default=1.0, metavar="W",
                       help="weight of the position residual in the steps: 1 (default) "
                       "weighs 1 m like 1 rad; 1000 weighs 1 mm like 1 rad, as the report's "
                       "toolbox model in mm did")


#: The text output of a numerical solve lists at most this many residuals (--json: all).
_RESIDUALS_SHOWN = 12


def _run_ik_numerical(args: argparse.Namespace, params: RobotParams, target: np.ndarray
                      ) -> int:
    from scara.kinematics import forward_kinematics, matrix_from_pose, scara_geometry
    from scara.model import Robot
    from scara.numerical_ik import METHOD_NAMES, solve

    names = [j.name for j in params.moving_joints]
    q0 = (np.zeros(params.nq) if args.q0 is None
          else q_in(args, params, parse_numbers([f"q0 {n}" for n in names], args.q0)))
    robot = Robot(params)
    result = solve(target, q0, args.method, robot=robot, tol_position=args.tol_position / MM_PER_M,
                   tol_yaw=args.tol_yaw, max_iterations=args.max_iterations,
                   limits="clamp" if args.strict else "ignore",
                   position_weight=args.position_weight)
    T_target = matrix_from_pose(target) if target.shape == (4,) else target
    T = (robot.tool_pose(result.q) if args.backend == "pinocchio"
         else forward_kinematics(result.q, scara_geometry(params)))
    check_mm = float(np.linalg.norm(T[:3, 3] - T_target[:3, 3])) * MM_PER_M
    for v in result.violations:
        warn(args, f"the solution is outside the limits of {v}")
    if not result.success:
        warn(args, f"{args.method} did not converge ({result.status.replace('_', ' ')} after "
             f"{result.iterations} iterations); final |p - p_target| = "
             f"{result.position_errors[-1] * MM_PER_M:.3g} mm")
    order = result.convergence_order
    if args.json:
        emit_json({
            "units": {"length": "mm", "angle": angle_unit(args),
                      "residuals": "SI 2-norm of (dp [m], dyaw [rad])"},
            "method": args.method, "method_name": METHOD_NAMES[args.method],
            "target": {"T_base_tool": pose_mm(T_target).tolist()},
            "q0": q_out(args, params, q0), "q_units": q_units(args, params),
            "q": q_out(args, params, result.q), "success": result.success,
            "status": result.status, "iterations": result.iterations,
            "branch": result.branch, "branch_label": result.branch_label,
            "fallback_steps": result.fallback_steps, "escapes": result.escapes,
            "violations": list(result.violations),
            "residuals": result.residuals.tolist(),
            "position_errors_mm": (result.position_errors * MM_PER_M).tolist(),
            "yaw_errors_rad": result.yaw_errors.tolist(),
            "convergence_order": order if math.isfinite(order) else None,
            "check_backend": args.backend, "position_error_mm": check_mm,
        })
        return 0 if result.success else 1
    p = args.precision
    au = angle_unit(args)
    x, y, z = T_target[:3, 3] * MM_PER_M
    yaw = math.atan2(T_target[1, 0], T_target[0, 0])
    start = ", ".join(f"{v:.{p}f} {u}" for v, u in
                      zip(q_out(args, params, q0), q_units(args, params), strict=True))
    print(f"target: x = {x:.{p}f} mm, y = {y:.{p}f} mm, z = {z:.{p}f} mm, "
          f"yaw = {angle_out(args, yaw):.{p}f} {au}")
    print(f"method: {METHOD_NAMES[args.method]} on Pinocchio's FK and Jacobian, "
          f"from q0 = ({start})")
    header = ["solution", *(f"{j.name} ({u})" for j, u in
                            zip(params.moving_joints, q_units(args, params), strict=True)),
              "branch", "flags"]
    flags = [f for f in (
        "" if result.success else "NOT CONVERGED",
        f"outside limits: {', '.join(result.violations)}" if result.violations else "",
        f"{result.fallback_steps} singular fallback step(s)" if result.fallback_steps else "",
        "escaped a singular stationary point" if result.escapes else "") if f]
    branch = ("none" if result.branch is None else
              "singular" if "singular" in (result.branch_label or "") else
              "theta2 >= 0" if result.branch > 0 else "theta2 < 0")
    print(format_table(header, [[args.method, *(f"{v:.{p}f}" for v in q_out(args, params,
                                                                          result.q)),
                                 branch, "; ".join(flags) or "ok"]]))
    print(f"{result.status.replace('_', ' ')} after {result.iterations} iterations; final "
          f"|p - p_target| = {result.position_errors[-1] * MM_PER_M:.2e} mm, |yaw error| = "
          f"{result.yaw_errors[-1]:.2e} rad; observed convergence order "
          + (f"{order:.2f}" if math.isfinite(order) and result.success else "n/a"))
    shown_steps = [f"{e:.1e}" for e in result.residuals]
    if len(shown_steps) > _RESIDUALS_SHOWN:
        half = _RESIDUALS_SHOWN // 2
        shown_steps = [*shown_steps[:half], f"... ({len(shown_steps) - 2 * half} more) ...",
                       *shown_steps[-half:]]
    print("residual |e| per accepted step (SI, m and rad): " + " ".join(shown_steps))
    print(f"check: |FK(q) - target| = {check_mm:.2e} mm ({args.backend} FK)")
    return 0 if result.success else 1


#: Row and column labels of the printed Jacobians.
_TWIST_ROWS = ("vx", "vy", "vz", "wx", "wy", "wz")


def _jacobian_units(params: RobotParams, si: bool) -> tuple[list[str], list[str], np.ndarray]:
    """Row labels, column labels and the (6, nq) factor from SI to the shown units."""
    length = "m" if si else "mm"
    rows = [f"{r} ({length}/s)" for r in _TWIST_ROWS[:3]] + [f"{r} (rad/s)"
                                                              for r in _TWIST_ROWS[3:]]
    columns, scale = [], np.ones((6, params.nq))
    for k, j in enumerate(params.moving_joints):
        prismatic = j.type == "prismatic"
        columns.append(f"{j.name} (per {length}/s)" if prismatic else f"{j.name} (per rad/s)")
        if not si:
            # revolute: m/rad -> mm/rad on the linear rows; prismatic: rad/m -> rad/mm
            if prismatic:
                scale[3:, k] = 1.0 / MM_PER_M
            else:
                scale[:3, k] = MM_PER_M
    return rows, columns, scale


def _add_jac(sub: Any, parents: dict[str, argparse.ArgumentParser]) -> None:
    p = sub.add_parser("jac", parents=[parents["params"], parents["deg"], parents["out"],
                                       parents["backend"]],
                       help="Jacobian, determinant, manipulability and singularity at q",
                       description="Print the 6x4 geometric Jacobian of the tool origin (the "
                       "report's ^0J, section 6.2: base axes, Pinocchio's LOCAL_WORLD_ALIGNED; "
                       "or --reference local for the tool's own axes), then det of the 4x4 "
                       "task Jacobian (rows x, y, z, yaw; report 6.3), Yoshikawa's "
                       "manipulability on the translational rows, the condition number of the "
                       "planar block, whether the arm is singular and which direction it "
                       "loses. Units mm and rad (per rad/s and mm/s of joint rate; per rad "
                       "also with --deg) unless --si.")
    p.add_argument("q", nargs="*", metavar="Q",
                   help="THETA1 THETA2 THETA3 (rad, or deg with --deg) D4 (mm)")
    p.add_argument("--reference", choices=("world_aligned", "local"), default="world_aligned",
                   help="axes of the twist: world_aligned = base axes (J_base, default), "
                   "local = tool axes (J_tool)")
    p.add_argument("--si", action="store_true", help="J and det in SI (m, rad), not mm")
    p.set_defaults(func=_run_jac)


def _run_jac(args: argparse.Namespace) -> int:
    from scara.jacobian import TASK_ROWS, geometric_jacobian, singularity, tool_jacobian
    from scara.kinematics import scara_geometry

    params = load(args)
    names = [j.name for j in params.moving_joints]
    q = q_in(args, params, parse_numbers(names, args.q))
    geometry = scara_geometry(params)
    if args.backend == "pinocchio":
        from scara.model import Robot

        J = Robot(params).jacobian(q, reference=args.reference)
    else:
        J = (geometric_jacobian if args.reference == "world_aligned" else tool_jacobian)(
            q, geometry)
    s = singularity(q, geometry)
    rows, columns, scale = _jacobian_units(params, args.si)
    area = "m^2" if args.si else "mm^2"
    area_scale = 1.0 if args.si else MM_PER_M**2
    shown = J * scale
    name = "J_base" if args.reference == "world_aligned" else "J_tool"
    axes = ("base axes (LOCAL_WORLD_ALIGNED; the report's ^0J)" if args.reference ==
            "world_aligned" else "tool axes (LOCAL)")
    direction = None if s.lost_direction is None else s.lost_direction.tolist()
    if args.json:
        length = "m" if args.si else "mm"
        emit_json({
            "units": {"length": length, "angle": angle_unit(args),
                      "J": f"rows v [{length}/s], w [rad/s] per unit joint rate [rad/s or "
                      f"{length}/s]",
                      "det": area, "manipulability": area,
                      "condition_number": "1 (null: infinite)"},
            "backend": args.backend, "reference": args.reference, "frame": params.tool_frame,
            "q": q_out(args, params, q), "q_units": q_units(args, params),
            "rows": rows, "columns": columns, name: shown.tolist(),
            "J_task": shown[list(TASK_ROWS)].tolist() if args.reference == "world_aligned"
            else None,
            "det": s.det * area_scale, "manipulability": s.manipulability * area_scale,
            "condition_number": s.condition_number if math.isfinite(s.condition_number)
            else None,
            "sin_theta2": s.sin_theta2, "singular": s.singular, "tolerance": s.tolerance,
            "lost_direction": direction,
        })
        return 0
    p = args.precision
    at = ", ".join(f"{v:.{p}f} {u}" for v, u in
                   zip(q_out(args, params, q), q_units(args, params), strict=True))
    print(f"{name} of {params.tool_frame}'s origin in {axes}, {args.backend}, at q = ({at}):")
    print(format_table(["", *columns], [[r, *(f"{round(v, p) + 0.0:.{p}f}" for v in row)]
                                        for r, row in zip(rows, shown, strict=True)]))
    a1a2 = geometry.a1 * geometry.a2 * area_scale
    print(f"det J_task (rows x, y, z, yaw) = {s.det * area_scale:.{p}f} {area}  "
          f"(= {a1a2:.6g} sin(theta2) {area}, report 6.3)")
    print(f"manipulability sqrt(det(J_v J_v^T)), J_v = rows x, y, z: "
          f"{s.manipulability * area_scale:.{p}f} {area}")
    print("condition number of the planar block (rows x, y; joints 1, 2): "
          + (f"{s.condition_number:.{p}f}" if math.isfinite(s.condition_number) else "inf"))
    if s.singular and direction is not None:
        d = ", ".join(f"{v + 0.0:.{p}f}" for v in direction)
        print(f"singular: yes (|sin theta2| = {abs(s.sin_theta2):.3g} < {s.tolerance:g}); "
              f"lost direction (base axes): ({d}), radial: the tool cannot move along it")
    else:
        print(f"singular: no (|sin theta2| = {abs(s.sin_theta2):.3g} >= {s.tolerance:g})")
    return 0


def _add_workspace(sub: Any, parents: dict[str, argparse.ArgumentParser]) -> None:
    from scara.workspace import MAX_RESOLUTION, MIN_RESOLUTION

    p = sub.add_parser("workspace", parents=[parents["params"]],
                       help="the reachable workspace under the joint limits (and a PNG)",
                       description="Compute the reachable workspace under the parameter "
                       "file's joint limits: the annulus of the top view per IK branch, the "
                       "tool's z range, the areas reached; with --png draw it (top view "
                       "shaded by manipulability with the singular circles, each branch "
                       "alone, side view). Needs matplotlib for --png: pip install "
                       "'scara[plot]'.")
    p.add_argument("--png", type=Path, metavar="FILE", help="write the picture here")
    p.add_argument("--resolution", type=int, default=501, metavar="N",
                   help=f"grid cells a side, {MIN_RESOLUTION}..{MAX_RESOLUTION} (default 501)")
    p.add_argument("--json", action="store_true", help="machine-readable summary (mm)")
    p.set_defaults(func=_run_workspace)


def _run_workspace(args: argparse.Namespace) -> int:
    from scara.workspace import BRANCHES, draw_workspace, workspace

    params = load(args)
    ws = workspace(params, resolution=args.resolution)
    reach = []
    for k in (0, 1):
        radii = ws.r[ws.side_reachable[k]] * MM_PER_M
        reach.append((float(radii.min()), float(radii.max())) if radii.size else None)
    area = MM_PER_M**2
    cell = (ws.x[1] - ws.x[0]) * MM_PER_M
    plot = None
    if args.png is not None:
        plot = draw_workspace(ws, args.png)
    if args.json:
        emit_json({
            "units": {"length": "mm", "area": "mm^2"}, "parameters": ws.source,
            "r_min": ws.r_min * MM_PER_M, "r_max": ws.r_max * MM_PER_M,
            "z_range": [z * MM_PER_M for z in ws.z_range],
            "grid": {"cells": args.resolution, "cell": cell},
            "area": {"either": ws.area() * area, "branch1": ws.area(0) * area,
                     "branch2": ws.area(1) * area, "annulus": ws.annulus_area * area},
            "radii": {"branch1": reach[0], "branch2": reach[1]},
            "png": str(args.png) if args.png else None,
        })
        return 0
    print(f"workspace of {ws.title}, joint limits from {ws.source}:")
    print(f"  annulus {ws.r_min * MM_PER_M:.6g} mm <= r <= {ws.r_max * MM_PER_M:.6g} mm; "
          f"singular circles r = {ws.r_min * MM_PER_M:.6g} mm (theta2 = pi) and "
          f"r = {ws.r_max * MM_PER_M:.6g} mm (theta2 = 0)")
    print(f"  tool z from {ws.z_range[0] * MM_PER_M:.6g} mm to {ws.z_range[1] * MM_PER_M:.6g} "
          f"mm (d4 in [{ws.lower[3] * MM_PER_M:.6g}, {ws.upper[3] * MM_PER_M:.6g}] mm)")
    for k, label in enumerate(BRANCHES):
        span = reach[k]
        radii = "nothing" if span is None else f"radii {span[0]:.4g} mm to {span[1]:.4g} mm"
        print(f"  {label}: {radii}, area {ws.area(k) * area:,.0f} mm^2")
    print(f"  either branch: area {ws.area() * area:,.0f} mm^2 on a {args.resolution} x "
          f"{args.resolution} grid ({cell:.3g} mm cells); the full annulus "
          f"pi (r_max^2 - r_min^2) = {ws.annulus_area * area:,.0f} mm^2")
    if plot is not None:
        print(f"wrote {plot.path}")
    return 0


# ------------------------------------------------------------------ dyn, verify (issue 4)


def _add_dyn(sub: Any, parents: dict[str, argparse.ArgumentParser]) -> None:
    p = sub.add_parser("dyn", parents=[parents["params"], parents["deg"], parents["out"],
                                       parents["strict"]],
                       help="inverse dynamics: tau, M, V and G at a state",
                       description="Print tau = M(q) ddq + V(q, dq) + G(q) and its terms at "
                       "a state: joint torques in N m (revolute) and N (prismatic), M(q) in "
                       "the report's units (kg mm^2 between revolute joints, kg mm between a "
                       "revolute and the prismatic joint, kg for the prismatic one), "
                       "V = C(q, dq) dq and G. Velocities in rad/s (deg/s with --deg) and "
                       "mm/s, accelerations in rad/s^2 and mm/s^2; both default to zero.")
    p.add_argument("q", nargs="*", metavar="Q",
                   help="THETA1 THETA2 THETA3 (rad, or deg with --deg) D4 (mm)")
    p.add_argument("--dq", nargs="+", metavar="DQ", help="joint velocities (4 numbers)")
    p.add_argument("--ddq", nargs="+", metavar="DDQ", help="joint accelerations (4 numbers)")
    p.add_argument("--method", choices=("pinocchio", "closed-form", "newton-euler"),
                   default="closed-form",
                   help="Pinocchio's RNEA/CRBA, the hand-derived closed form (default), or "
                   "the own Newton-Euler recursion")
    _add_file_options(p, "q as for scara fk, theta1_dot_rad_per_s..d4_dot_mm_per_s, "
                      "theta1_ddot_rad_per_s2..d4_ddot_mm_per_s2 (NPY (N, 12))",
                      "tau1_Nm,tau2_Nm,tau3_Nm,tau4_N,within_limits,status (NPY (N, 4))")
    p.set_defaults(func=_run_dyn)


def _run_dyn(args: argparse.Namespace) -> int:
    from scara.dynamics import equations_of_motion
    from scara.model import Robot

    params = load(args)
    if _batch_mode(args, Q=bool(args.q), **{"--dq": args.dq is not None,
                                           "--ddq": args.ddq is not None}):
        from scara.batch_jobs import dyn_job

        return _run_batch(args, dyn_job(params, args.method, args.deg))
    names = [j.name for j in params.moving_joints]
    q = q_in(args, params, parse_numbers(names, args.q))
    zero = ["0"] * params.nq
    dq = q_in(args, params, parse_numbers([f"d{n}" for n in names], args.dq or zero))
    ddq = q_in(args, params, parse_numbers([f"dd{n}" for n in names], args.ddq or zero))
    for v in Robot(params).limit_violations(q):
        if args.strict:
            raise _cli_limit_error(args, params, v)
        warn(args, _limit_message(args, params, v) + " (the dynamics ignore the limits)")
    try:
        eom = equations_of_motion(q, dq, ddq, args.method, params)
    except ParameterError as e:
        if args.method != "closed-form":
            raise
        raise UsageError(f"{e} (--method pinocchio or newton-euler take any robot)") from e
    revolute = np.array([j.type == "revolute" for j in params.moving_joints])
    force_units = ["N m" if r else "N" for r in revolute]
    # M_ij in kg m^(number of revolute joints among i, j) -> kg mm^...: x 1000 each.
    scale = np.where(revolute, MM_PER_M, 1.0)
    M = eom.M * scale[:, None] * scale[None, :]
    length = ["mm^2", "mm", ""]
    M_units = [[("kg " + length[2 - int(a) - int(b)]).strip() for b in revolute]
               for a in revolute]
    au = angle_unit(args)
    rate_units = [f"{au}/s" if r else "mm/s" for r in revolute]
    accel_units = [f"{au}/s^2" if r else "mm/s^2" for r in revolute]
    if args.json:
        emit_json({
            "units": {"length": "mm", "angle": au, "tau": force_units, "M": M_units},
            "method": args.method,
            "q": q_out(args, params, q), "q_units": q_units(args, params),
            "dq": q_out(args, params, dq), "dq_units": rate_units,
            "ddq": q_out(args, params, ddq), "ddq_units": accel_units,
            "tau": eom.tau.tolist(), "M_ddq": eom.M_ddq.tolist(), "V": eom.V.tolist(),
            "G": eom.G.tolist(), "M": M.tolist(),
        })
        return 0
    p = args.precision

    def state(values: list[float], units: list[str]) -> str:
        return ", ".join(f"{v:.{p}f} {u}" for v, u in zip(values, units, strict=True))

    print(f"tau = M(q) ddq + V(q, dq) + G(q), {args.method}, at")
    print(f"  q   = ({state(q_out(args, params, q), q_units(args, params))})")
    print(f"  dq  = ({state(q_out(args, params, dq), rate_units)})")
    print(f"  ddq = ({state(q_out(args, params, ddq), accel_units)})")

    def number(v: float) -> str:
        """Fixed decimals, or scientific notation for what they round away (tau3 ~ 1e-5)."""
        v = float(v) + 0.0
        return f"{v:.{p}f}" if v == 0.0 or abs(v) >= 0.5 * 10.0**-p else f"{v:.{max(p - 1, 1)}e}"

    rows = [[n, u, *(number(v[k]) for v in (eom.tau, eom.M_ddq, eom.V, eom.G))]
            for k, (n, u) in enumerate(zip(names, force_units, strict=True))]
    print(format_table(["joint", "unit", "tau", "M ddq", "V = C dq", "G"], rows))
    print(f"\nM(q), rows and columns {', '.join(names)} (kg mm^2 between revolute joints, "
          "kg mm between a revolute and a prismatic joint, kg between prismatic joints):")
    print(format_matrix(M, p))
    print("\n" + ", ".join(f"G{k + 1} = {g + 0.0:.6g} {u}"
                           for k, (g, u) in enumerate(zip(eom.G, force_units, strict=True))))
    return 0


def _add_verify(sub: Any, parents: dict[str, argparse.ArgumentParser]) -> None:
    from scara.verify import DEFAULT_SAMPLES

    p = sub.add_parser("verify", help="run every cross-check of the project",
                       description="Run every cross-check of the project (closed forms vs "
                       "Pinocchio vs yourdfpy, IK round trips, the report's tables, the three "
                       "dynamics implementations, M, C, G, energy) on random samples and "
                       "print a table: quantity, methods compared, max error, tolerance, "
                       "pass/fail. Exit status 1 when any check fails.")
    p.add_argument("--samples", type=_count, default=DEFAULT_SAMPLES, metavar="N",
                   help=f"random samples per check (default {DEFAULT_SAMPLES:,})")
    p.add_argument("--seed", type=int, default=0, help="base random seed (default 0)")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(func=_run_verify)


def _run_verify(args: argparse.Namespace) -> int:
    from dataclasses import asdict

    from scara.verify import run_checks

    rows = run_checks(samples=args.samples, seed=args.seed)
    failed = [r for r in rows if not r.passed]
    if args.json:
        checks = [{k: (v if not isinstance(v, float) or math.isfinite(v) else None)
                   for k, v in asdict(r).items()} for r in rows]  # NaN is not JSON
        emit_json({"samples": args.samples, "seed": args.seed, "passed": not failed,
                   "units": "each check's 'unit' (rel: relative)", "checks": checks})
        return 1 if failed else 0
    table = [[r.quantity, r.methods, f"{r.samples:,}", f"{r.error:.3g}",
              f"{r.bound} {r.tolerance:.3g}", r.unit, "pass" if r.passed else "FAIL",
              r.note] for r in rows]
    print(format_table(["quantity", "methods compared", "samples", "max error", "tolerance",
                        "unit", "result", "note"], table))
    if failed:
        print(f"\n{len(failed)} of {len(rows)} checks FAILED: "
              + "; ".join(f"{r.quantity} ({r.methods})" for r in failed))
        return 1
    print(f"\nall {len(rows)} checks passed ({args.samples:,} samples, seed {args.seed})")
    return 0


# ------------------------------------------------------------------ batch files (issue 6)


def _add_file_options(p: argparse.ArgumentParser, columns_in: str, columns_out: str) -> None:
    from scara.batch_jobs import BAD_ROWS_SHOWN

    group = p.add_argument_group(
        "batch files",
        "--input FILE --output FILE computes every row of FILE (.csv whose header names "
        "each column with its unit, _deg and _m accepted too; or .npy in mm and rad, deg "
        "with --deg) and writes every row, bad ones as nan rows with the reason in the CSV "
        f"status column; the first {BAD_ROWS_SHOWN} bad rows are named on stderr. Exit "
        "status 0 when every row was computed, 1 when some rows were bad input, 2 for an "
        "unusable file (or --strict and a bad row: nothing is written). A progress bar "
        "shows on stderr when it is a terminal.")
    group.add_argument("--input", type=Path, metavar="FILE", help=f"rows in: {columns_in}")
    group.add_argument("--output", type=Path, metavar="FILE", help=f"rows out: {columns_out}")


def _batch_mode(args: argparse.Namespace, **given: bool) -> bool:
    """True for a batch run (--input and --output), after refusing what does not fit it.

    Args:
        args: The parsed command line.
        given: Name -> whether that one-row argument was given.

    Raises:
        UsageError: Only one of --input and --output, or a one-row argument beside them.
    """
    if args.input is None and args.output is None:
        return False
    if args.input is None or args.output is None:
        raise UsageError("--input FILE and --output FILE go together")
    extra = [name for name, present in given.items() if present]
    if extra:
        raise UsageError(f"give either {' '.join(extra)} or --input FILE, not both")
    return True


#: What each count of a batch run means, for its warning on stderr.
_BATCH_WARNINGS = {
    "fk": {"outside_limits": "rows are outside the joint limits (within_limits = 0)"},
    "dyn": {"outside_limits": "rows are outside the joint limits (within_limits = 0; the "
            "dynamics ignore the limits)"},
    "ik": {"unreachable": "targets are unreachable (reachable = 0, nan solutions)",
           "outside_limits": "targets have a solution outside the joint limits "
           "(sol1_within_limits or sol2_within_limits = 0)"},
}


def _run_batch(args: argparse.Namespace, job: Any) -> int:
    """Run a batch job from --input to --output and report it; 1 when rows were bad."""
    from scara.batch_jobs import run

    s = run(job, args.input, args.output, strict=args.strict)
    for _, where, reason in s.shown:
        sys.stderr.write(f"scara {s.command}: {s.input}, {where}: {reason}\n")
    csv = Path(s.output).suffix.lower() == ".csv"
    if s.bad:
        named = "" if s.bad == len(s.shown) else f" (the first {len(s.shown)} named above)"
        why = "; the status column says why" if csv else ""
        sys.stderr.write(f"scara {s.command}: {s.bad:,} of {s.rows:,} rows are bad input"
                         f"{named}: written as nan rows{why}\n")
    for key, text in _BATCH_WARNINGS[s.command].items():
        if s.counts.get(key):
            warn(args, f"{s.counts[key]:,} of {s.rows:,} {text}")
    if args.json:
        emit_json({
            "command": s.command, "method": s.method, "input": s.input, "output": s.output,
            "input_layout": s.layout, "columns": s.columns,
            "units": "in the column names (_mm, _rad, _deg, _Nm, _N, _per_s, _per_s2); "
                     "flags 1, 0 or nan",
            "strict": args.strict, "rows": s.rows, "computed": s.computed, "bad_input": s.bad,
            "bad_rows_shown": [{"row": r, "where": w, "reason": why} for r, w, why in s.shown],
            "counts": s.counts,
            "check": None if s.check is None else {"position_error_mm": s.check[0],
                                                   "rotation_error": s.check[1]},
        })
        return 1 if s.bad else 0
    labels = {"outside_limits": "outside the joint limits"}
    counts = "".join(f", {v:,} {labels.get(k, k)}" for k, v in s.counts.items())
    print(f"wrote {s.output}: {s.rows:,} rows from {s.input} ({s.method}): {s.computed:,} "
          f"computed, {s.bad:,} bad input{counts}")
    if s.check is not None:
        reachable = s.computed - s.counts.get("unreachable", 0)
        print(f"check: max |FK(q) - target| = {s.check[0]:.2e} mm, max |R - R_target| = "
              f"{s.check[1]:.2e} over both solutions of the {reachable:,} reachable targets")
    return 1 if s.bad else 0


#: Each command: a function that adds its subparser (and sets ``func``).
COMMANDS: list[Callable[[Any, dict[str, argparse.ArgumentParser]], None]] = [
    _add_info,
    _add_fk,
    _add_ik,
    _add_urdf,
    _add_view,
    _add_jac,  # issue 3
    _add_workspace,  # issue 3
    _add_dyn,
    _add_verify,
]


def build_parser() -> argparse.ArgumentParser:
    """The ``scara`` argument parser with every command."""
    parents: dict[str, argparse.ArgumentParser] = {name: _Parser(add_help=False) for name in
               ("params", "deg", "out", "backend", "strict")}
    parents["params"].add_argument("--params", type=Path, metavar="FILE",
                                   help="parameter file (default: the report's SCARA)")
    parents["deg"].add_argument("--deg", action="store_true",
                                help="angles in degrees instead of radians")
    parents["out"].add_argument("--json", action="store_true",
                                help="machine-readable output (states its units)")
    parents["out"].add_argument("--precision", type=_precision, default=4, metavar="N",
                                help="decimals in the text output (default 4)")
    parents["backend"].add_argument("--backend", choices=("closed-form", "pinocchio"),
                                    default="closed-form",
                                    help="closed-form (hand-derived) or pinocchio (URDF)")
    parents["strict"].add_argument("--strict", action="store_true",
                                   help="joint-limit violations are errors, not warnings")
    parser = _Parser(prog="scara", description=__doc__,
                     formatter_class=argparse.RawDescriptionHelpFormatter)
    from scara import __version__

    parser.add_argument("--version", action="version", version=f"scara {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    for add in COMMANDS:
        add(sub, parents)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit status (0 ok, 2 bad input).

    Args:
        argv: Arguments without the program name; None for ``sys.argv[1:]``.
    """
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as e:  # --help, --version, or a usage error already printed
        return int(e.code) if isinstance(e.code, int) else 2
    try:
        return int(args.func(args))
    except ScaraError as e:
        message = " ".join(str(e).split())  # one line, whatever the message holds
        sys.stderr.write(f"scara {args.command}: error: {message}\n")
        return 2
    except BrokenPipeError:
        # The reader went away (`scara info | head`): not an error of ours. Point stdout
        # at devnull so that Python's exit flush does not raise again.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 0


if __name__ == "__main__":
    raise SystemExit(main())
