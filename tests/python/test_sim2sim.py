"""Sim-to-sim: the 2×3 rectangle on the 60 s figure-eight, closed loop with omniform's structure
controller (same delay, gains and motor loop, see sim2sim.py), in MuJoCo on the exported MJCF
(motor actuators) against `omniform simulate --model dynamic` with the same physics settings.

Figures measured with these tests are in docs/export.md ("Cross-validation against MuJoCo")."""

from __future__ import annotations

import csv
import json
import subprocess

import numpy as np
import pytest

from conftest import ROOT, cli_path
from engines import engine
from sim2sim import DT, figure8, run_closed_loop

DURATION = 60.0


def cli(*args):
    out = subprocess.run([str(cli_path()), *map(str, args)], cwd=ROOT, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    return out


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    return {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}


@pytest.fixture(scope="module")
def work(tmp_path_factory):
    engine("mujoco")
    tmp = tmp_path_factory.mktemp("sim2sim")
    result = tmp / "rect.result.json"
    cli("optimize", ROOT / "formations/rectangle-2x3.json", "--out", result, "--energy-check", "none")
    return tmp, result


def formation_with(tmp, result, name, headings):
    """A formation file: the result's modules with other headings."""
    doc = json.loads(result.read_text())
    doc.pop("optimization", None)
    doc.pop("energy_check", None)
    for m, h in zip(doc["modules"], headings):
        m["heading"] = h
    path = tmp / f"{name}.json"
    path.write_text(json.dumps(doc))
    return path


def both_engines(tmp, formation, friction):
    """(omniform's report and CSV columns, MuJoCo's run) for `formation` at wheel friction μ."""
    physics = tmp / f"mu-{friction}.json"
    physics.write_text(json.dumps({"wheel_friction": friction}))
    stem = f"{formation.stem}-{friction}"
    report, series = tmp / f"{stem}.json", tmp / f"{stem}.csv"
    cli("simulate", formation, "--trajectory", "figure8", "--model", "dynamic",
        "--physics", physics, "--out", report, "--csv", series)
    mjcf = tmp / f"{stem}.xml"
    cli("export", formation, "--format", "mjcf", "--actuator", "motor", "--physics", physics,
        "--out", mjcf)
    doc = json.loads(formation.read_text())
    ids = [m["id"] for m in doc["modules"]]
    import omniform

    f = omniform.Formation.load(str(formation))
    matrix = omniform.kinematic_matrix(f.positions, f.headings, f.wheel_radius)
    run = run_closed_loop(str(mjcf), ids, matrix, DURATION)
    return json.loads(report.read_text()), read_csv(series), run


@pytest.fixture(scope="module")
def grippy(work):
    tmp, result = work
    return both_engines(tmp, result, 0.8)


def test_the_reference_is_omniforms_figure_eight(grippy):
    _, series, _ = grippy
    for k in range(0, len(series["t"]), 97):
        pose, _ = figure8(series["t"][k])
        ref = [series["x_ref"][k], series["y_ref"][k], series["psi_ref"][k]]
        np.testing.assert_allclose(pose, ref, rtol=0, atol=1e-15)


def rms_xy(series):
    return float(np.sqrt(np.mean(series["e_x"] ** 2 + series["e_y"] ** 2)))


def position_gap(series, run):
    """Distance between the two runs' positions at every period, m."""
    mj = np.array(run.poses)
    return np.hypot(*(mj[:, :2] - np.c_[series["x"], series["y"]]).T)


def test_mujoco_tracks_and_spends_like_omniform_at_grippy_friction(grippy):
    report, series, run = grippy
    assert abs(run.rms_xy() - rms_xy(series)) < 0.2e-3, (run.rms_xy(), rms_xy(series))
    assert abs(run.energy / report["energy"] - 1.0) < 0.01, (run.energy, report["energy"])


def test_mujoco_stays_within_0_2_mm_of_omniform_at_grippy_friction(grippy):
    _, series, run = grippy
    gap = position_gap(series, run)
    assert gap.max() < 0.2e-3, f"max gap: {gap.max() * 1e3:.3f} mm at t = {series['t'][gap.argmax()]} s"


def test_the_two_ledgers_agree_term_by_term_at_grippy_friction(grippy):
    # The rollers' rolling resistance is the rim's main loss in both engines (MuJoCo's soft dry
    # friction once delivered a tenth of it); copper and drivetrain losses follow the wheels.
    report, _, run = grippy
    terms = {
        "rolling": (run.rolling_j, report["rolling_loss_j"], 0.2),
        "copper": (run.copper_j, report["copper_loss_j"], 0.15),
        "drivetrain": (run.drivetrain_j, report["drivetrain_loss_j"], 0.05),
    }
    for name, (mujoco, omni, tol) in terms.items():
        assert abs(mujoco / omni - 1.0) < tol, (name, mujoco, omni)
    # What MuJoCo loses in its floor contacts (the 24-roller wheel's bumps) stays a small part.
    assert run.contact_j < 0.01 * run.electrical_j, (run.contact_j, run.electrical_j)


def test_mujoco_and_omniform_agree_where_wheels_can_slip(work):
    tmp, result = work
    report, series, run = both_engines(tmp, result, 0.05)
    assert abs(run.rms_xy() - rms_xy(series)) < 0.2e-3, (run.rms_xy(), rms_xy(series))
    assert abs(run.energy / report["energy"] - 1.0) < 0.01, (run.energy, report["energy"])


@pytest.fixture(scope="module")
def slippery(work):
    tmp, result = work
    return both_engines(tmp, result, 0.02)


def test_at_mu_0_02_the_sum_of_squares_agrees_within_3_percent(slippery):
    report, _, run = slippery
    assert abs(run.energy / report["energy"] - 1.0) < 0.03, (run.energy, report["energy"])


def test_at_mu_0_02_the_tracking_errors_agree_within_half_a_millimetre(slippery):
    _, series, run = slippery
    assert abs(run.rms_xy() - rms_xy(series)) < 0.5e-3, (run.rms_xy(), rms_xy(series))


@pytest.fixture(scope="module")
def fig4(work, grippy):
    """name → (omniform report, CSV, MuJoCo run) for the optimized, random and alternating
    headings at μ = 0.8, and compare's configurations."""
    tmp, result = work
    cmp = tmp / "compare.json"
    cli("compare", result, "--trajectory", "figure8", "--model", "dynamic", "--out", cmp)
    configs = {c["configuration"]: c for c in json.loads(cmp.read_text())["configurations"]}
    runs = {"optimized": grippy}
    for name in ("random", "alternating"):
        path = formation_with(tmp, result, name, configs[name]["headings"])
        runs[name] = both_engines(tmp, path, 0.8)
    return runs, configs


def ranking(runs, omni, mujoco):
    names = sorted(runs)
    a = sorted(names, key=lambda n: omni(runs[n]))
    b = sorted(names, key=lambda n: mujoco(runs[n]))
    return a, b, {n: (omni(runs[n]), mujoco(runs[n])) for n in names}


def test_the_fig4_ranking_by_sum_of_squares_is_the_same_in_both_engines(fig4):
    runs, configs = fig4
    a, b, figures = ranking(runs, lambda r: r[0]["energy"], lambda r: r[2].energy)
    assert a == b, f"Σω²: omniform {a}, MuJoCo {b}: {figures}"
    for name in runs:
        assert runs[name][0]["energy"] == pytest.approx(configs[name]["energy"], rel=1e-12)
        assert abs(runs[name][2].energy / runs[name][0]["energy"] - 1.0) < 0.01, (name, figures)


def test_the_fig4_ranking_by_electrical_energy_is_the_same_in_both_engines(fig4):
    runs, _ = fig4
    a, b, figures = ranking(runs, lambda r: r[0]["electrical_energy_j"], lambda r: r[2].electrical_j)
    assert a == b, f"electrical: omniform {a}, MuJoCo {b}: {figures}"
