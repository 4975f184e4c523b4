"""optimize, Result and check against the CLI's files, bit for bit."""

from __future__ import annotations

import json

import numpy as np
import pytest

import omniform
from conftest import FORMATIONS, ROOT, without_elapsed


@pytest.mark.parametrize("path", FORMATIONS, ids=lambda p: p.stem)
def test_result_equals_cli_result_file(path, cli, tmp_path):
    out = tmp_path / "cli.result.json"
    proc = cli("optimize", path, "--out", out)
    assert proc.returncode == 0, proc.stderr
    want = json.loads(out.read_text())
    r = omniform.optimize(omniform.Formation.load(path))
    assert without_elapsed(r.to_dict()) == without_elapsed(want)
    # The saved text equals the CLI's file byte for byte but for the elapsed_s line.
    mine = tmp_path / "py.result.json"
    r.save(mine)
    assert r.to_json() == mine.read_text()

    def lines(text: str) -> list:
        return [ln for ln in text.splitlines(True) if '"elapsed_s"' not in ln]

    assert lines(mine.read_text()) == lines(out.read_text())
    opt = want["optimization"]
    assert np.array_equal(r.headings, [m["heading"] for m in want["modules"]])
    for key in ["objective", "cond", "sigma_max", "sigma_min", "lower_bound", "gap", "rank"]:
        assert getattr(r, key) == opt[key], key
    assert r.energy_check == want["energy_check"]


def test_options_reach_the_optimizer(cli, tmp_path):
    path = ROOT / "formations" / "ring-12.json"
    out = tmp_path / "ring.json"
    args = ["--seed", "7", "--starts", "3", "--solver", "pso", "--energy-check", "none"]
    proc = cli("optimize", path, "--out", out, *args)
    assert proc.returncode == 0, proc.stderr
    r = omniform.optimize(
        str(path), seed=7, starts=3, solver="pso", energy_check="none", threads=1
    )
    assert without_elapsed(r.to_dict()) == without_elapsed(json.loads(out.read_text()))
    assert r.energy_check is None
    assert r.to_dict()["optimization"]["seed"] == 7


def test_thread_count_never_changes_the_result():
    f = omniform.Formation.load(ROOT / "formations" / "flower-7.json")
    one = omniform.optimize(f, threads=1, energy_check="none")
    two = omniform.optimize(f, threads=2, energy_check="none")
    assert without_elapsed(one.to_dict()) == without_elapsed(two.to_dict())


def test_bad_optimize_arguments_raise():
    f = omniform.Formation.load(ROOT / "formations" / "triangle.json")
    with pytest.raises(ValueError, match="solver"):
        omniform.optimize(f, solver="gradient")
    with pytest.raises(ValueError, match=r"starts: 0 is not in 1\.\.=100000"):
        omniform.optimize(f, starts=0)
    with pytest.raises(ValueError, match="energy_check"):
        omniform.optimize(f, energy_check="fast")
    with pytest.raises(ValueError, match="expected a Formation"):
        omniform.optimize(3.5)


def test_check_equals_cli_json(cli, tmp_path):
    result = tmp_path / "rect.result.json"
    assert cli("optimize", ROOT / "formations/rectangle-2x3.json", "--out", result).returncode == 0
    proc = cli("check", result, "--format", "json", "--max-cond", "10")
    assert proc.returncode == 0, proc.stderr
    want = json.loads(proc.stdout)[0]
    assert omniform.check(str(result), max_cond=10) == want
    assert omniform.check(omniform.Formation.load(result), max_cond=10) == want
    assert want["verdict"] == "pass"


def test_check_reports_rank_deficiency():
    line = omniform.Formation.load(ROOT / "formations" / "line-4.json")
    row = omniform.check(line, headings=[0.0] * 4)
    assert row["verdict"] == "fail" and row["rank"] < 3
    assert "rank" in row["reason"]
    assert omniform.check(omniform.optimize(line, energy_check="none"))["verdict"] == "pass"


def test_check_errors_name_the_problem():
    tri = omniform.Formation.load(ROOT / "formations" / "triangle.json")
    with pytest.raises(omniform.FormationError, match=r"triangle\.json: field `modules`"):
        omniform.check(tri)
    with pytest.raises(ValueError, match="has 3 modules but headings gives 2"):
        omniform.check(tri, headings=[0.0, 1.0])
    with pytest.raises(ValueError, match="max_cond must be a number"):
        omniform.check(tri, headings=[0.0, 1.0, 2.0], max_cond=0.5)


def test_certify_matches_the_cli(cli, tmp_path):
    path = ROOT / "formations" / "line-4.json"
    out = tmp_path / "line.result.json"
    proc = cli("optimize", path, "--out", out, "--certify", "--certify-limit", "5000")
    assert proc.returncode == 0, proc.stderr
    want = json.loads(out.read_text())["optimization"]["certificate"]
    got = omniform.optimize(str(path), certify=True, certify_limit=5000).certificate
    for c in (want, got):
        c.pop("elapsed_s")
    assert got == want and got["status"] == "proven" and got["nodes"] > 0
    assert omniform.optimize(str(path)).certificate is None
    with pytest.raises(ValueError, match="certify"):
        omniform.optimize(str(path), certify=True, certify_tol=-1.0)
