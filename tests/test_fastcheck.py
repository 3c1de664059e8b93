"""scara.checks.float64_vectors, the hot paths' input test: the compiled one (the C
extension scara._fastcheck), the Python one and an oracle written with numpy's own
isfinite and dtype comparison agree on every kind of input."""

from __future__ import annotations

import array

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from scara import checks

PY = checks._float64_vectors_py
NATIVE_F64 = np.dtype("=f8")


def compiled():
    """The compiled check (the suite's environment builds it: see the first test)."""
    from scara._fastcheck import float64_vectors

    return float64_vectors


def oracle(n: int, *arrays: object) -> bool:
    """The rule in other words: numpy's dtype equality (which tells byte orders apart)
    and its isfinite ufunc."""
    return all(
        type(a) is np.ndarray
        and a.dtype == NATIVE_F64
        and a.shape == (n,)
        and bool(np.isfinite(a).all())
        for a in arrays
    )


def test_the_compiled_check_is_built_and_in_use():
    """pip builds scara._fastcheck with the package when a C compiler is there (this
    suite's environment has one): a failed build would only slow Robot, silently."""
    assert checks.COMPILED_CHECK, (
        "scara._fastcheck was not built: install a C compiler and the Python headers, "
        "then reinstall (pip install -e .)"
    )
    assert checks.float64_vectors is compiled()
    from scara import _robot_dynamics, model
    from scara.kinematics import numerical_ik

    for module in (model, _robot_dynamics):
        assert module._float64_vectors is compiled()
    assert numerical_ik.float64_vectors is compiled()


def odd_layouts(q: np.ndarray) -> dict[str, object]:
    """The same four float64 values in every layout and wrapper a caller might pass."""
    with np.errstate(all="ignore"):  # (NaN to integers, 1e308 to float16)
        return _odd_layouts(q)


def _odd_layouts(q: np.ndarray) -> dict[str, object]:
    wide = np.zeros((4, 3))
    wide[:, 1] = q
    unaligned = np.frombuffer(b"\0" + q.tobytes(), dtype=np.float64, offset=1)
    return {
        "contiguous": q.copy(),
        "strided view": wide[:, 1],
        "reversed view": q[::-1].copy()[::-1],
        "unaligned": unaligned,
        "read-only": np.frombuffer(q.tobytes(), dtype=np.float64),
        "big-endian": q.astype(">f8"),
        "little-endian spelled out": q.astype("<f8"),
        "float32": q.astype(np.float32),
        "float16": q.astype(np.float16),
        "int64": q.astype(np.int64),
        "complex": q.astype(complex),
        "object": q.astype(object),
        "bool": q.astype(bool),
        "(4, 1)": q.reshape(4, 1),
        "(1, 4)": q.reshape(1, 4),
        "(2, 4)": np.stack([q, q]),
        "(3,)": q[:3],
        "(5,)": np.append(q, 0.0),
        "masked": np.ma.masked_array(q),
        "subclass": q.view(type("Sub", (np.ndarray,), {})),
        "list": q.tolist(),
        "tuple": tuple(q.tolist()),
        "array.array": array.array("d", q.tolist()),
        "memoryview": memoryview(q.copy()),
        "float": float(q[0]),
        "None": None,
        "str": "0 0 0 0",
    }


@pytest.mark.parametrize(
    "values",
    [
        [0.3, -0.4, 0.5, 0.2],
        [0.0, -0.0, 5e-324, 1.7976931348623157e308],  # subnormal, largest finite
        [1e308, 1e308, 1e308, 1e308],  # finite, though their sum is not
        [np.nan, 0.0, 0.0, 0.0],
        [0.0, np.inf, 0.0, 0.0],
        [0.0, 0.0, -np.inf, 0.0],
        [0.0, 0.0, 0.0, np.nan],
    ],
)
def test_every_layout_and_wrapper(values):
    q = np.array(values)
    for name, a in odd_layouts(q).items():
        expected = oracle(4, a)
        assert compiled()(4, a) is expected, name
        assert PY(4, a) is expected, name
    # what the oracle says of the plain array, spelled by hand
    assert oracle(4, q) is bool(np.isfinite(values).all())


@settings(max_examples=400, deadline=None)
@given(
    arrays=st.lists(
        hnp.arrays(
            dtype=st.sampled_from(["=f8", ">f8", "<f8", "f4", "i8", "c16"]),
            shape=st.sampled_from([(4,), (3,), (0,), (4, 1), ()]),
        )  # (the floats' elements include NaN and both infinities)
        | st.none()
        | st.floats(),
        max_size=4,
    ),
    n=st.sampled_from([4, 3, 0, -1]),
)
def test_any_arrays_any_n(arrays, n):
    """Any number of arguments: True only when every one passes, in both checks."""
    expected = oracle(n, *arrays)
    assert compiled()(n, *arrays) is expected
    assert PY(n, *arrays) is expected


def test_a_million_random_vectors_against_isfinite():
    """10^6 seeded vectors, a quarter with NaN or an infinity somewhere (each value's
    place and sign random), against numpy's isfinite row by row."""
    rng = np.random.default_rng(2026)
    rows = rng.uniform(-1e3, 1e3, (1_000_000, 4)) * 10.0 ** rng.integers(-300, 300, (1_000_000, 4))
    bad = rng.random(len(rows)) < 0.25
    where = rng.integers(0, 4, len(rows))
    rows[bad, where[bad]] = rng.choice([np.nan, np.inf, -np.inf], bad.sum())
    expected = np.isfinite(rows).all(axis=1)
    check = compiled()
    got = np.fromiter((check(4, row) for row in rows), bool, len(rows))
    np.testing.assert_array_equal(got, expected)
    assert 0.2 < 1 - expected.mean() < 0.3  # the bad rows are there
    sample = rng.choice(len(rows), 20_000, replace=False)  # the Python one, on a sample
    assert [PY(4, row) for row in rows[sample]] == expected[sample].tolist()


@pytest.mark.parametrize("n", ["4", 4.0, None])
def test_n_must_be_an_int(n):
    q = np.zeros(4)
    for check in (compiled(), PY):
        with pytest.raises(TypeError, match="n must be an int"):
            check(n, q)
    with pytest.raises(TypeError, match="n must be an int"):
        compiled()()
