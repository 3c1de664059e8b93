"""The tables of scripts/bench.py's results, as text and as the docs/performance.md page.

``report(results)`` is what the benchmark prints; ``markdown_page(results, command)`` the
documentation page, the same tables with the explanations around them. Both take the
dictionary that ``scripts/bench.py --json`` writes.
"""

from __future__ import annotations

from typing import Any

#: Why a target is missed when it is (what limits it), keyed by the start of its name.
REASONS = {
    "checked Robot": (
        "the method call and its argument tests (~0.07 us) and the input test in Python "
        "(~0.15-0.3 us an array: its type and dtype, then its values as four floats, "
        "summed; RNEA tests q, dq, ddq and its result) against a 0.45-1 us Pinocchio "
        "call; other work on the machine slows the Python part more than Pinocchio's"
    ),
    "one-target numerical IK (numba)": (
        "the compiled solve itself takes ~1 us (numba's call with five arrays ~0.4 us of "
        "it); checking the options, the target and the start and building the result in "
        "Python add ~2 us, and a (4, 4) target the one-matrix checks of pose_from_matrix "
        "(~1 us)"
    ),
}

#: What an information row means, keyed by the start of its name.
NOTES = {
    "batch FK vs the write bound": (
        "compute-bound: three sine/cosine pairs a row; the ratio moves 2x between machines "
        "with their memory speed"
    ),
    "batch J_base vs the write bound": "compute-bound, as FK",
    "batch IK (both branches) vs the write bound": (
        "a row needs one acos, two atan2 and a sqrt from libm (~60 ns; numba has no "
        "vectorised libm) for 74 bytes written"
    ),
    "batch inverse dynamics vs the write bound": (
        "a row reads 96 bytes (q, dq, ddq: once for the compiled finiteness check, once to "
        "compute) and the 32 it writes once more for theirs, plus ~150 flops"
    ),
    "Robot check=False": "the method call and its argument tests alone",
    "one-target numerical IK (pinocchio)": (
        "a Python-float iteration around Pinocchio's FK and Jacobian, ~6 us a step, against "
        "ik_LM's C++ loop"
    ),
    "per-row time": (
        "the larger size no longer fits the caches the smaller one does: a kernel near the "
        "write bound slows per row with the memory level, not with N"
    ),
}


def table(header: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def fmt(v: float | None, digits: int = 3) -> str:
    return "-" if v is None else f"{v:.{digits}g}"


def machine_line(results: dict[str, Any]) -> str:
    m = results["machine"]
    v = m["versions"]
    caches = ", ".join(f"{k} {c}" for k, c in m["caches"].items())
    return (
        f"machine: {m['cpu']} ({m['nproc']} cores; {caches}); numpy {v['numpy']}, "
        f"pinocchio {v['pinocchio']}, numba {v['numba']}, roboticstoolbox "
        f"{v['roboticstoolbox']}; medians of {results['repeats']} runs; load average "
        f"{m['load_start']:.1f} at the start, {m['load_end']:.1f} at the end (other work "
        f"on the {m['nproc']} cores)"
    )


def single_table(results: dict[str, Any]) -> str:
    rows = [
        [
            r["call"],
            fmt(r["raw_us"]),
            fmt(r["checked_us"]),
            f"{r['checked_ratio']:.2f}",
            fmt(r["unchecked_us"]),
            f"{r['unchecked_ratio']:.2f}",
        ]
        for r in results["single"]["rows"]
    ]
    header = ["call", "raw Pinocchio us", "Robot us", "Robot / raw", "check=False us", "/ raw"]
    t = results["single"]["thread_safety_ns"]
    m = results["single"]["pose_from_matrix"]
    return (
        table(header, rows)
        + f"\n\nthread safety, per call: the per-thread Data {t['local']:.0f} ns, "
        f"a lock (acquire + release) {t['lock']:.0f} ns\n\n"
        f"pose_from_matrix: one (4, 4) matrix {m['one_us']:.2f} us a call; "
        f"{m['batch_n']:,} at once {m['batch_ns']:.0f} ns a matrix"
    )


def batch_table(results: dict[str, Any]) -> str:
    backends = [b for b in ("numba", "numpy") if f"{b}_ns" in results["batch"][0]]
    rows = []
    for r in results["batch"]:
        loop = r.get("pinocchio_loop_ns")
        rows.append(
            [
                r["kernel"],
                f"{r['n']:.0e}",
                *(fmt(r[f"{b}_ns"]) for b in backends),
                fmt(loop),
                f"{r['out_bytes']}",
                fmt(r["write_bound_ns"]),
                f"{r['bandwidth_gbs']:.1f}",
                *(f"{r[f'{b}_bound_ratio']:.2f}" for b in backends),
            ]
        )
    header = [
        "kernel",
        "N",
        *(f"{b} ns/row" for b in backends),
        "Pinocchio loop ns/row",
        "bytes out/row",
        "write bound ns/row",
        "fill GB/s",
        *(f"{b} / bound" for b in backends),
    ]
    return table(header, rows)


def scaling_line(results: dict[str, Any]) -> str:
    if not results["scaling"]:
        return "scaling: numba not installed"
    a, b = results["scaling_sizes"]
    parts = [
        f"{k} {v['change']:+.0%} (rounds {v['low']:+.0%} ... {v['high']:+.0%})"
        for k, v in results["scaling"].items()
    ]
    return f"per-row time of the compiled kernels from N = {a:.0e} to {b:.0e}: " + "; ".join(parts)


def rtb_tables(results: dict[str, Any]) -> str:
    rtb = results["rtb"]
    if "skipped" in rtb:
        return f"roboticstoolbox-python rows skipped: {rtb['skipped']}"
    a, ik = rtb["agreement"], rtb["ik"]
    rows = [
        ["batch FK, ns/row (ets().eval)", "fk"],
        ["J_base, ns/row (jacob0 per row)", "jacob0"],
        ["batch inverse dynamics, ns/row (rne)", "rne"],
    ]
    rows = [
        [
            n,
            fmt(rtb[k]["rtb_ns"]),
            fmt(rtb[k]["scara_ns"]),
            f"{rtb[k]['speedup']:.1f}",
        ]
        for n, k in rows
    ]
    ik_rows = [
        (
            "IK: batch analytic, both branches, us/pose",
            ik["analytic_batch_us"],
            ik["analytic_speedup"],
            0,
        )
    ]
    ik_rows += [
        (f"IK: one target, scara {one_target(name)}, us/solve", v["us"], v["speedup"], 2)
        for name, v in ik["single"].items()
    ]
    ik_rows += [
        (f"IK: batched, scara {name}, us/target", v["us"], v["speedup"], 1)
        for name, v in ik["batched"].items()
    ]
    rows += [
        [name, fmt(ik["ik_LM_us"]), fmt(us), f"{speedup:.{digits}f}"]
        for name, us, speedup, digits in ik_rows
    ]
    success = ", ".join(f"{one_target(k)} {v['success']:.1%}" for k, v in ik["single"].items())
    batched = ", ".join(
        f"{k} {v['success']:.1%} of {v['targets']:,}" for k, v in ik["batched"].items()
    )
    return (
        f"(same robot: max |difference| FK {a['fk']:.1e}, jacob0 {a['jacob0']:.1e}, rne "
        f"{a['rne']:.1e} N m)\n\n"
        + table(["operation", "roboticstoolbox", "scara", "rtb / scara (> 1: scara faster)"], rows)
        + f"\n\nIK success over the same {ik['targets']} targets and starts: ik_LM "
        f"{ik['ik_LM_success']:.1%}; {success}; batched: {batched}"
    )


def one_target(name: str) -> str:
    """'dls numba matrix' -> 'dls numba, (4, 4) matrix'."""
    method_backend, _, form = name.rpartition(" ")
    return f"{method_backend}, {'(4, 4) matrix' if form == 'matrix' else '(4,) pose'}"


def targets_table(results: dict[str, Any]) -> str:
    rows = []
    for t in results["targets"]:
        note = t["note"]
        if t["met"] is False:
            reason = next((r for k, r in REASONS.items() if t["target"].startswith(k)), "")
            note = "; ".join(x for x in (note, reason) if x)
        result = "-" if t["met"] is None else ("met" if t["met"] else "MISSED")
        rows.append([t["target"], t["goal"], fmt(t["ratio"]), result, note])
    return table(["target", "goal", "measured", "result", "note"], rows)


def information_table(results: dict[str, Any]) -> str:
    rows = []
    for r in results["information"]:
        note = next((n for k, n in NOTES.items() if r["quantity"].startswith(k)), "")
        note = "; ".join(x for x in (r["note"], note) if x)
        rows.append([r["quantity"], f"{fmt(r['value'])} {r['unit']}".strip(), note])
    return table(["quantity", "measured", "note"], rows)


def memory_line(results: dict[str, Any]) -> str:
    mem = results["memory"]
    return (
        f"peak memory of FK on N = {mem['n']:.0e}: {mem['peak_mb']:.0f} MB traced "
        f"(output {mem['output_mb']:.0f} MB, input {mem['input_mb']:.0f} MB)"
    )


def report(results: dict[str, Any]) -> str:
    """The benchmark's printed tables."""
    return "\n\n".join(
        [
            machine_line(results),
            "### Single calls (us per call)\n\n" + single_table(results),
            "### Batches (ns per row) and the write bound\n\n" + batch_table(results),
            scaling_line(results),
            "### Against roboticstoolbox-python, side by side\n\n" + rtb_tables(results),
            memory_line(results),
            "### Targets\n\n" + targets_table(results),
            "### Information (no goal)\n\n" + information_table(results),
            "",
        ]
    )


PAGE = """# Performance

Measured by `scripts/bench.py`, one run on one machine, everything side by side in one
process. This page is that run's output: `{command}` regenerates it (the numbers move
with the machine's load; the ratios are what to compare, and the scaling row says how
much one run moves).

{machine}

## How the numbers are taken

- Every time is a median over repeated runs; variants compared with each other (scara
  against raw Pinocchio, against roboticstoolbox-python, a kernel against its write
  bound) are measured in turn within every repeat, so they share the machine's moments;
  a ratio between two of them is the median over the repeats of their two times in
  the same repeat (on this shared machine the speed of both moves by up to 2x within
  a minute, the ratio of the same repeat by a few percent).
- **The write bound** of a batch kernel is the time to fill arrays of the size and
  type of its output (`ndarray.fill`), measured in the same run next to the kernel:
  bytes of output per row over the write bandwidth the machine gives at that size. A
  kernel cannot beat it; "/ bound" is how far from it a kernel is (information, not a
  target: see the last section).
- The compiled kernels compute sines and cosines with branch-free polynomials (range
  reduction by pi/2 with fused multiply-adds, near-minimax polynomials to r^13 and
  r^14), which the compiler vectorises: numba from the package index has no vectorised
  libm, and a libm call costs about ten times a row's other arithmetic. They are within
  2 ulp of libm over the whole reduction range (|x| <= 1.6e6 rad, libm beyond); a row
  needs the sines and cosines of three angles at most, their sums by angle addition.
  FK and the Jacobians work in blocks of 16 rows (so the memory writes one block while
  the next one's sines are computed) and write each row of T or J as one vector store;
  every batch kernel checks its inputs (finite, |d4| bounded) in one compiled pass
  before it writes a row.
- One-target numerical IK is compared with roboticstoolbox-python's C++ `ets().ik_LM`
  (mask [1, 1, 1, 0, 0, 1], tol 1e-16, that is |e| < 1.4e-8) on the same reachable
  targets from the same starts (+-0.5 rad, +-50 mm), scara's tolerances set to the same
  1.4e-8 m and rad. "numba" is the compiled one-target path `solve()` takes when numba is
  installed, "pinocchio" the Python-float iteration on Pinocchio (`backend="pinocchio"`).
  scara is given each target in both forms a user has: the (4,) pose and the (4, 4)
  matrix `forward_kinematics` returns (ik_LM always takes the matrix).

## Single calls: the checked `Robot` against raw Pinocchio

{single}

`Robot` checks every input (a finite native float64 (4,) array takes a fast path, tested
in Python by `scara.checks.float64_vectors4`: its type and dtype, then its values
unpacked into four floats (which checks the shape) and summed, a sum finite only when
every value is; lists, other dtypes and batches the general one), so one `Robot` can be
shared by threads: the Jacobian, RNEA, CRBA and ABA are one Pinocchio call each, which
holds the GIL from start to end, and compute in one `Data` kept for such calls; FK
(`framesForwardKinematics`, then the pose read from a live view of `data.oMf`, also the
raw column's calls) computes in the calling thread's own `Data`, whose lookup costs the
attribute read above, cheaper than a lock. A (4, 4) matrix given to `pose_from_matrix`
alone takes a lane of plain float arithmetic that accepts only what the batched checks
accept (anything else, and every matrix they refuse, goes to them).

## Batches against the write bound and a Pinocchio loop

{batches}

{scaling}

## Against roboticstoolbox-python

{rtb}

{memory}

## Targets

{targets}

## Information

Measured and printed for what they tell, with no goal: how far each batch kernel is
from its write bound (FK and J_base are compute-bound at three sine/cosine pairs a row,
so the ratio follows the machine's memory speed and load: 1.6-2.3x on one quiet
machine, 2.6-3.8x on another, more while other work runs), the unchecked `Robot`
calls, the Pinocchio-backed numerical IK, the per-row change with N, and
`pose_from_matrix`.

{information}
"""


def markdown_page(results: dict[str, Any], command: str) -> str:
    """docs/performance.md from one run's results."""
    return PAGE.format(
        command=command,
        machine=machine_line(results),
        single=single_table(results),
        batches=batch_table(results),
        scaling=scaling_line(results),
        rtb=rtb_tables(results),
        memory=memory_line(results),
        targets=targets_table(results),
        information=information_table(results),
    )
