"""kinematic_matrix and objective against an independent numpy construction."""

from __future__ import annotations

import numpy as np
import pytest

import omniform
from conftest import ROOT

R = 0.028


def numpy_matrix(positions: np.ndarray, headings: np.ndarray, r: float) -> np.ndarray:
    """Row i = (1/R)[cos θ_i, sin θ_i, x_i sin θ_i − y_i cos θ_i], built here with numpy only."""
    c, s = np.cos(headings), np.sin(headings)
    x, y = positions[:, 0], positions[:, 1]
    return np.stack([c, s, x * s - y * c], axis=-1) / r


def numpy_objective(m: np.ndarray) -> float:
    s = np.linalg.svd(m, compute_uv=False)
    return s[0] / s[-1] + s[0] ** 2


@pytest.fixture
def rectangle():
    return omniform.Formation.load(ROOT / "formations" / "rectangle-2x3.json")


def test_kinematic_matrix_equals_numpy(rectangle):
    rng = np.random.default_rng(5)
    p = rectangle.positions
    for _ in range(20):
        h = rng.uniform(-4, 4, len(p))
        np.testing.assert_allclose(
            omniform.kinematic_matrix(p, h, R), numpy_matrix(p, h, R), rtol=1e-14, atol=1e-12
        )


def test_kinematic_matrix_batch_shape_and_rows(rectangle):
    rng = np.random.default_rng(6)
    p = rectangle.positions
    hs = rng.uniform(0, np.pi, (7, len(p)))
    m = omniform.kinematic_matrix(p, hs, 0.03)
    assert m.shape == (7, len(p), 3)
    for k in range(7):
        np.testing.assert_allclose(m[k], numpy_matrix(p, hs[k], 0.03), rtol=1e-14, atol=1e-12)
    # A Fortran-ordered or strided batch gives the same numbers.
    np.testing.assert_array_equal(omniform.kinematic_matrix(p, np.asfortranarray(hs), 0.03), m)
    np.testing.assert_array_equal(omniform.kinematic_matrix(p, hs[::2], 0.03), m[::2])


def test_objective_equals_numpy_svd(rectangle):
    rng = np.random.default_rng(7)
    p = rectangle.positions
    hs = rng.uniform(0, np.pi, (200, len(p)))
    got = omniform.objective(p, hs, R)
    want = np.array([numpy_objective(numpy_matrix(p, h, R)) for h in hs])
    assert got.shape == (200,)
    np.testing.assert_allclose(got, want, rtol=1e-9)
    assert omniform.objective(p, hs[3], R) == got[3]


def test_objective_at_the_optimum_is_the_result(rectangle):
    r = omniform.optimize(rectangle, energy_check="none")
    f = omniform.objective(rectangle.positions, r.headings, rectangle.wheel_radius)
    assert f == pytest.approx(r.objective, rel=1e-12)
    assert f >= r.lower_bound - 1e-9


def test_rank_deficient_objective_is_infinite():
    line = omniform.Formation.load(ROOT / "formations" / "line-4.json")
    assert omniform.objective(line.positions, np.zeros(4)) == np.inf


def test_bad_shapes_raise():
    p = np.zeros((3, 2))
    with pytest.raises(ValueError, match=r"positions: expected shape \(n, 2\)"):
        omniform.objective(np.zeros((3, 3)), np.zeros(3))
    with pytest.raises(ValueError, match="headings: expected 3 headings per row"):
        omniform.kinematic_matrix(p, np.zeros((2, 4)))
    with pytest.raises(ValueError, match=r"headings: expected shape \(n,\) or \(k, n\)"):
        omniform.objective(p, np.zeros((1, 1, 3)))
    with pytest.raises(ValueError, match="wheel_radius: must be a positive"):
        omniform.objective(p, np.zeros(3), 0.0)
