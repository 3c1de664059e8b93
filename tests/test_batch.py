"""Batched kernels: both backends against the single-row closed forms and Pinocchio."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import random_q

from scara import batch
from scara.errors import InputError
from scara.kinematics import (
    forward_kinematics,
    inverse_kinematics,
    inverse_kinematics_batch,
    pose_from_matrix,
)

#: Batch and single-row results are the same formulas in float64: the issue's bound.
AGREE_TOL = 1e-12
BACKENDS = ["numpy", "numba"]


@pytest.fixture(scope="module")
def qs():
    return random_q(np.random.default_rng(61), 20_000, spread=2 * np.pi)


@pytest.mark.parametrize("backend", BACKENDS)
def test_fk_matches_single_rows_and_pinocchio(backend, qs, robot):
    T = batch.fk(qs, backend=backend, chunk=777)  # a chunk size that does not divide N
    for k in range(0, len(qs), 997):
        np.testing.assert_allclose(T[k], forward_kinematics(qs[k]), rtol=0, atol=AGREE_TOL)
    sample = qs[:500]
    np.testing.assert_allclose(T[:500], robot.tool_pose(sample), rtol=0, atol=AGREE_TOL)


def test_fk_backends_agree(qs):
    np.testing.assert_allclose(batch.fk(qs, backend="numba"), batch.fk(qs, backend="numpy"),
                               rtol=0, atol=AGREE_TOL)


@pytest.mark.parametrize("backend", BACKENDS)
def test_fk_fills_the_callers_out(backend, qs):
    out = np.full((len(qs), 4, 4), np.nan)
    result = batch.fk(qs, out=out, backend=backend)
    assert result is out
    assert np.isfinite(out).all()
    with pytest.raises(InputError, match="out must be"):
        batch.fk(qs, out=np.empty((len(qs), 4, 3)), backend=backend)
    with pytest.raises(InputError, match="out must be"):
        batch.fk(qs, out=np.empty((len(qs), 4, 4), dtype=np.float32), backend=backend)


@pytest.mark.parametrize("backend", BACKENDS)
def test_ik_matches_the_reference_and_round_trips(backend, qs):
    poses = pose_from_matrix(forward_kinematics(qs))
    poses[::50, 0] += 1.0  # some unreachable rows
    got = batch.ik(poses, backend=backend, chunk=1000)
    ref = inverse_kinematics_batch(poses)
    np.testing.assert_array_equal(got.reachable, ref.reachable)
    np.testing.assert_array_equal(got.singular, ref.singular)
    np.testing.assert_array_equal(got.within_limits, ref.within_limits)
    np.testing.assert_allclose(got.q, ref.q, rtol=0, atol=AGREE_TOL)  # NaN where unreachable
    ok = got.reachable
    for k in (0, 1):
        np.testing.assert_allclose(forward_kinematics(got.q[ok, k]), forward_kinematics(qs[ok]),
                                   rtol=0, atol=AGREE_TOL)
    for k in range(1, len(qs), 1999):
        if ok[k]:
            single = np.stack([s.q for s in inverse_kinematics(poses[k])])
            np.testing.assert_allclose(got.q[k, : len(single)], single, rtol=0, atol=AGREE_TOL)


@pytest.mark.parametrize("backend", BACKENDS)
def test_ik_edges_and_d4_range(backend):
    poses = np.array([[0.5, 0.0, -0.1, 0.0],       # outer edge: singular
                      [0.0, 0.05, -0.1, 0.0],      # inner edge: singular
                      [0.3, 0.2, -0.3615, 0.0],    # needs d4 = 419.5 mm
                      [0.6, 0.0, -0.1, 0.0]])      # outside
    got = batch.ik(poses, backend=backend, d4_range=(0.102, 0.302))
    ref = inverse_kinematics_batch(poses, d4_range=(0.102, 0.302))
    np.testing.assert_array_equal(got.reachable, [True, True, False, False])
    np.testing.assert_array_equal(got.singular, [True, True, False, False])
    np.testing.assert_array_equal(got.q, ref.q)


@pytest.mark.parametrize("bad", [np.zeros((3, 3)), np.zeros(4), [[0.0, np.nan, 0.0, 0.2]]])
def test_bad_input(bad):
    with pytest.raises(InputError):
        batch.fk(bad)


def test_unknown_backend():
    with pytest.raises(batch.BackendError, match="unknown"):
        batch.fk(np.zeros((1, 4)), backend="cuda")
