"""omniform's whole `optimize` process against a scipy Nelder-Mead solve of the same problem.

In one run, interleaved (one of each per round, after warm-up rounds that are not counted), this
times
  * the whole process `omniform optimize FORMATION --out FILE` as a subprocess, wall clock from
    spawn to exit: start-up, reading and checking the file, the search, the quick energy check
    and writing the result;
  * scipy's solve alone, in this interpreter (imports, file reading and M's set-up not counted):
    what a typical script does, `scipy.optimize.minimize(f, x0, method="Nelder-Mead")` with its
    default tolerances from 32 random starts in [0, π)^n, f(θ) = cond(M) + σmax(M)² from numpy's
    SVD (docs/design.md), a large finite penalty where M loses rank;
and prints the median, minimum and maximum of each, the ratio of the medians, both objectives and
the load average before and after (timings on a loaded machine mean little).

Each round runs omniform twice in a row: the first run follows the scipy solve of the round before
(the machine's caches hold Python's and numpy's memory, as for a script that calls omniform once
between other work), the second follows the first ("warm": as for a script that calls it in a
loop). The ratio is the first run's; the warm figures are printed beside it.

    python3 benches/whole_process.py [--binary target/release/omniform] \
        [--formation formations/rectangle-2x3.json] [--runs 30] [--warmup 3] [--starts 32] \
        [--other-binary OLD]

`--other-binary OLD` also times OLD's whole process in every round (e.g. a build of the previous
commit), so the two are compared in the same run.

Needs numpy and scipy (`pip install numpy scipy`) and a release build (`cargo build --release`).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from scipy.optimize import minimize

ROOT = Path(__file__).resolve().parent.parent
DEFAULT_WHEEL_RADIUS = 0.028
#: f where M has rank < 3 (finite, so that Nelder-Mead keeps going).
RANK_PENALTY = 1e12


def structure(path: Path) -> tuple[np.ndarray, float]:
    """Module centres in the structure frame (m, origin at the centroid unless the file gives
    `origin`) and the wheel radius (m) of a formation file."""
    f = json.loads(path.read_text())
    if any("x" not in m or "y" not in m for m in f["modules"]):
        raise SystemExit(
            f"{path}: modules placed by `attach` (no x, y): pass a result file of "
            "`omniform optimize`, which has every module's coordinates"
        )
    p = np.array([[m["x"], m["y"]] for m in f["modules"]], dtype=float)
    origin = np.array(f["origin"], dtype=float) if "origin" in f else p.mean(axis=0)
    return p - origin, float(f.get("wheel_radius", DEFAULT_WHEEL_RADIUS))


def objective(theta: np.ndarray, p: np.ndarray, r: float) -> float:
    """cond(M) + σmax(M)² for headings `theta` (rad), numpy's SVD and rank rule."""
    c, s = np.cos(theta), np.sin(theta)
    m = np.stack([c, s, p[:, 0] * s - p[:, 1] * c], axis=1) / r
    sv = np.linalg.svd(m, compute_uv=False)
    if sv[-1] <= max(m.shape) * np.finfo(float).eps * sv[0]:
        return RANK_PENALTY
    return float(sv[0] / sv[-1] + sv[0] ** 2)


def scipy_solve(p: np.ndarray, r: float, starts: int, seed: int) -> float:
    """The best f of Nelder-Mead (scipy's defaults) from `starts` seeded random starts."""
    rng = np.random.default_rng(seed)
    best = np.inf
    for _ in range(starts):
        x0 = rng.uniform(0.0, np.pi, len(p))
        res = minimize(objective, x0, args=(p, r), method="Nelder-Mead")
        best = min(best, res.fun)
    return best


def omniform_process(binary: Path, formation: Path, out: Path) -> float:
    """Wall time (s) of one whole `omniform optimize FORMATION --out OUT` process."""
    t0 = time.perf_counter()
    subprocess.run(
        [str(binary), "optimize", str(formation), "--out", str(out)],
        check=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    return time.perf_counter() - t0


def summary(name: str, times: list[float]) -> str:
    ms = [t * 1e3 for t in times]
    return (
        f"{name}: median {statistics.median(ms):.2f} ms (min {min(ms):.2f}, max {max(ms):.2f}, "
        f"{len(ms)} runs)"
    )


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--binary", type=Path, default=ROOT / "target" / "release" / "omniform")
    ap.add_argument("--formation", type=Path, default=ROOT / "formations" / "rectangle-2x3.json")
    ap.add_argument("--runs", type=int, default=30, help="counted rounds (default 30)")
    ap.add_argument("--warmup", type=int, default=3, help="uncounted rounds first (default 3)")
    ap.add_argument("--starts", type=int, default=32, help="scipy's random starts (default 32)")
    ap.add_argument("--seed", type=int, default=1, help="seed of scipy's starts (default 1)")
    ap.add_argument("--other-binary", type=Path, help="another build to time in every round")
    args = ap.parse_args(argv)
    if args.runs < 1 or args.warmup < 0 or args.starts < 1:
        ap.error("--runs and --starts must be at least 1, --warmup at least 0")
    for b in [args.binary, args.other_binary]:
        if b is not None and not b.is_file():
            ap.error(f"{b}: no such binary (run `cargo build --release` first)")
    p, r = structure(args.formation)
    load_before = os.getloadavg()
    ours: list[float] = []
    warm: list[float] = []
    theirs: list[float] = []
    other: list[float] = []
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "result.json"
        for k in range(args.warmup + args.runs):
            if args.other_binary is not None:
                t_other = omniform_process(args.other_binary, args.formation, out)
                if k >= args.warmup:
                    other.append(t_other)
            t_ours = omniform_process(args.binary, args.formation, out)
            t_warm = omniform_process(args.binary, args.formation, out)
            t0 = time.perf_counter()
            f_scipy = scipy_solve(p, r, args.starts, args.seed)
            t_theirs = time.perf_counter() - t0
            if k >= args.warmup:
                ours.append(t_ours)
                warm.append(t_warm)
                theirs.append(t_theirs)
        f_ours = json.loads(out.read_text())["optimization"]["objective"]
    load_after = os.getloadavg()
    ratio = statistics.median(theirs) / statistics.median(ours)
    print(f"formation {args.formation.name}, n = {len(p)}")
    print(summary("omniform optimize --out, whole process", ours))
    print(summary("the same, run again at once (warm)", warm))
    print(summary(f"scipy Nelder-Mead solve alone ({args.starts} starts)", theirs))
    warm_ratio = statistics.median(theirs) / statistics.median(warm)
    print(f"ratio of the medians: {ratio:.1f}x (warm: {warm_ratio:.1f}x)")
    if other:
        print(summary(f"{args.other_binary} (other binary), whole process", other))
        print(f"its ratio: {statistics.median(theirs) / statistics.median(other):.1f}x")
    print(f"objective: omniform {f_ours:.6f}, scipy {f_scipy:.6f} ({f_scipy - f_ours:+.3f})")
    print("load average before %.2f %.2f %.2f, after %.2f %.2f %.2f" % (*load_before, *load_after))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
