"""scara: the 3RP SCARA of the course report, from the command line.

Lengths are in millimetres and angles in radians (the report's units) unless --deg is
given; --json prints machine-readable output that states its units. Errors in the
input print one line on stderr and exit with status 2.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, NoReturn

import numpy as np

from scara.errors import ParameterError, ScaraError
from scara.params import RobotParams, default_params, load_params

MM_PER_M = 1000.0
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


def _precision(text: str) -> int:
    """Parse --precision: an integer from 0 to 15."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if not 0 <= value <= 15:
        raise argparse.ArgumentTypeError(f"{value} is not in 0..15")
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
    p.set_defaults(func=_run_fk)


def _run_fk(args: argparse.Namespace) -> int:
    params = load(args)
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
    p.set_defaults(func=_run_dyn)


def _run_dyn(args: argparse.Namespace) -> int:
    from scara.dynamics import equations_of_motion
    from scara.model import Robot

    params = load(args)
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


def _samples(text: str) -> int:
    """Parse --samples: a positive integer."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"{value} is not a positive integer")
    return value


def _add_verify(sub: Any, parents: dict[str, argparse.ArgumentParser]) -> None:
    from scara.verify import DEFAULT_SAMPLES

    p = sub.add_parser("verify", help="run every cross-check of the project",
                       description="Run every cross-check of the project (closed forms vs "
                       "Pinocchio vs yourdfpy, IK round trips, the report's tables, the three "
                       "dynamics implementations, M, C, G, energy) on random samples and "
                       "print a table: quantity, methods compared, max error, tolerance, "
                       "pass/fail. Exit status 1 when any check fails.")
    p.add_argument("--samples", type=_samples, default=DEFAULT_SAMPLES, metavar="N",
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


#: Each command: a function that adds its subparser (and sets ``func``).
COMMANDS: list[Callable[[Any, dict[str, argparse.ArgumentParser]], None]] = [
    _add_info,
    _add_fk,
    _add_ik,
    _add_urdf,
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


if __name__ == "__main__":
    raise SystemExit(main())
