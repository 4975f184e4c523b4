"""Batch objective over 10,000 heading vectors against a numpy loop (printed, never asserted on time)."""

from __future__ import annotations

import time

import numpy as np

import omniform
from conftest import ROOT

K = 10_000


def numpy_loop(p: np.ndarray, hs: np.ndarray, r: float) -> np.ndarray:
    """What a numpy user writes: build M and take its SVD for each heading vector."""
    out = np.empty(len(hs))
    x, y = p[:, 0], p[:, 1]
    for k, h in enumerate(hs):
        c, s = np.cos(h), np.sin(h)
        m = np.stack([c, s, x * s - y * c], axis=1) / r
        sv = np.linalg.svd(m, compute_uv=False)
        out[k] = sv[0] / sv[-1] + sv[0] ** 2
    return out


def best_of(fn, repeats: int = 3) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def test_batch_objective_benchmark(capsys):
    f = omniform.Formation.load(ROOT / "formations" / "rectangle-2x3.json")
    p, r = f.positions, f.wheel_radius
    hs = np.random.default_rng(1).uniform(0, np.pi, (K, len(p)))
    ours = omniform.objective(p, hs, r)
    np.testing.assert_allclose(ours, numpy_loop(p, hs, r), rtol=1e-9)
    t_ours = best_of(lambda: omniform.objective(p, hs, r))
    t_loop = best_of(lambda: numpy_loop(p, hs, r), repeats=1)
    with capsys.disabled():
        print(
            f"\nbatch objective, n = {len(p)}, {K} heading vectors: omniform {t_ours * 1e3:.2f} ms, "
            f"numpy loop {t_loop * 1e3:.1f} ms, {t_loop / t_ours:.0f}x faster"
        )
