"""omniform: optimal wheel headings, control and simulation for modular omnidirectional robots.

A structure of n docked single-wheeled modules drives with wheel speeds Ω = M V (rad/s) for a twist
V = (v_x, v_y, ψ̇) (m/s, m/s, rad/s) in the structure frame; row i of M (1/m) is
(1/R)[cos θ_i, sin θ_i, r_ix sin θ_i − r_iy cos θ_i]. ``optimize`` finds the wheel headings θ
(rad) minimizing f = cond(M) + σ_max(M)² and certifies how far they can be from the optimum.

Everything is computed by the omniform Rust library (the same code as the ``omniform`` command
line, so results match its files bit for bit); this package converts arrays and dicts. SI units
throughout: metres, radians, seconds.

Example::

    import omniform
    f = omniform.Formation.load("formations/rectangle-2x3.json")
    r = omniform.optimize(f, seed=1)
    r.headings, r.objective, r.gap
    run = omniform.simulate(r, "figure8")
    run["report"]["energy"], run["series"]["x"]
"""

from __future__ import annotations

from typing import Any, Dict, Iterable, List, Tuple, Union

import numpy as np

from . import _omniform
from ._omniform import (
    DEFAULT_SEED,
    MAX_LINEAR_SPEED,
    MODULE_DIAMETER,
    WHEEL_RADIUS,
    Formation,
    FormationError,
    OmniformError,
    Result,
    SimulationError,
    Sweep,
    SweepError,
    __version__,
    check,
    optimize,
    simulate,
    sweep,
)

__all__ = [
    "DEFAULT_SEED",
    "MAX_LINEAR_SPEED",
    "MODULE_DIAMETER",
    "WHEEL_RADIUS",
    "Formation",
    "FormationError",
    "OmniformError",
    "Result",
    "SimulationError",
    "Sweep",
    "SweepError",
    "__version__",
    "check",
    "kinematic_matrix",
    "objective",
    "optimize",
    "simulate",
    "sweep",
    "sweep_table",
]


def _batch(positions: Any, headings: Any) -> Tuple[np.ndarray, np.ndarray, bool]:
    """(n, 2) positions and a (k, n) batch of headings as C-contiguous float64; True if one vector."""
    p = np.ascontiguousarray(positions, dtype=np.float64)
    h = np.asarray(headings, dtype=np.float64)
    if p.ndim != 2:
        raise ValueError(f"positions: expected shape (n, 2), got {p.shape}")
    single = h.ndim == 1
    if h.ndim not in (1, 2):
        raise ValueError(f"headings: expected shape (n,) or (k, n), got {h.shape}")
    return p, np.ascontiguousarray(h.reshape(1, -1) if single else h), single


def kinematic_matrix(
    positions: Any, headings: Any, wheel_radius: float = WHEEL_RADIUS
) -> np.ndarray:
    """M (1/m) with Ω = M V: positions (n, 2) in m, headings (n,) or (k, n) in rad, R in m.

    Returns an (n, 3) array, or (k, n, 3) for a batch of k heading vectors.
    """
    p, h, single = _batch(positions, headings)
    m = _omniform.evaluate_batch(p, h, float(wheel_radius), "matrix")
    return m[0] if single else m


def objective(
    positions: Any, headings: Any, wheel_radius: float = WHEEL_RADIUS
) -> Union[float, np.ndarray]:
    """f = cond(M) + σ_max(M)² (σ in 1/m): a float for headings (n,), an array (k,) for (k, n).

    Positions in m, headings in rad, R in m; ∞ where M is rank-deficient. The batch runs in
    the library with the GIL released (the optimizer's fast path, accurate to a few ulps of ‖MᵀM‖).
    """
    p, h, single = _batch(positions, headings)
    f = _omniform.evaluate_batch(p, h, float(wheel_radius), "objective")
    return float(f[0]) if single else f


def sweep_table(rows: Iterable[Dict[str, Any]]) -> Dict[str, Union[np.ndarray, List[np.ndarray]]]:
    """Sweep rows as columns: one array per key (`name` as str, counts as int, the rest as float;
    `headings` as a list of per-row arrays in rad, since n varies; with `certify=True` also
    `certified_lower_bound` and `status` as str). No pandas needed."""
    rows = list(rows)
    keys = ["name", "n", "objective", "cond", "sigma_max", "sigma_min", "lower_bound", "gap",
            "rank", "headings", "evaluations", "elapsed_s"]
    if rows and all("status" in r for r in rows):
        keys += ["certified_lower_bound", "status"]
    ints = {"n", "rank", "evaluations"}
    table: Dict[str, Union[np.ndarray, List[np.ndarray]]] = {}
    for key in keys:
        values = [r[key] for r in rows]
        if key == "headings":
            table[key] = [np.asarray(v, dtype=np.float64) for v in values]
        elif key in ("name", "status"):
            table[key] = np.array(values, dtype=str)
        elif key in ints:
            table[key] = np.array(values, dtype=np.int64)
        else:
            table[key] = np.array([np.nan if v is None else v for v in values], dtype=np.float64)
    return table
