"""benches/whole_process.py: its scipy script solves omniform's problem, and the comparison runs."""

from __future__ import annotations

import importlib.util
import json
import re

import numpy as np
import pytest

from conftest import FORMATIONS, ROOT, cli_path


def whole_process():
    """The comparison script as a module."""
    spec = importlib.util.spec_from_file_location(
        "whole_process", ROOT / "benches" / "whole_process.py"
    )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("path", FORMATIONS, ids=lambda p: p.stem)
def test_the_scipy_objective_is_the_one_omniform_minimizes(cli, tmp_path, path):
    wp = whole_process()
    out = tmp_path / "r.json"
    proc = cli("optimize", path, "--out", out, "--starts", "1", "--energy-check", "none")
    assert proc.returncode == 0, proc.stderr
    result = json.loads(out.read_text())
    p, r = wp.structure(out)  # a result file has every module's coordinates
    headings = np.array([m["heading"] for m in result["modules"]])
    f = wp.objective(headings, p, r)
    assert f == pytest.approx(result["optimization"]["objective"], rel=1e-9, abs=0.0)
    # A heading vector that loses rank gets the finite penalty: all wheels parallel.
    assert wp.objective(np.zeros(len(p)), p, r) == wp.RANK_PENALTY
    if any("attach" in m for m in json.loads(path.read_text())["modules"]):
        with pytest.raises(SystemExit, match="attach"):
            wp.structure(path)


def test_the_comparison_runs_and_scipy_stays_above_the_certified_bound(capsys):
    wp = whole_process()
    binary = str(cli_path())
    args = ["--binary", binary, "--other-binary", binary, "--runs", "2", "--warmup", "1"]
    assert wp.main([*args, "--starts", "2"]) == 0
    out = capsys.readouterr().out
    assert "whole process: median" in out and "ratio of the medians" in out
    assert "run again at once (warm): median" in out and "(warm: " in out
    assert "(other binary), whole process: median" in out and "its ratio" in out
    m = re.search(r"objective: omniform (\S+), scipy (\S+) ", out)
    assert m, out
    ours, theirs = float(m[1]), float(m[2])
    # The rectangle's result is within its reported gap (0.0121) of the certified lower bound,
    # so no heading vector, scipy's included, can be lower than that.
    assert np.isfinite(theirs) and theirs >= ours - 0.0121


def test_bad_arguments_are_refused(capsys):
    wp = whole_process()
    with pytest.raises(SystemExit) as e:
        wp.main(["--runs", "0"])
    assert e.value.code == 2
    assert "--runs" in capsys.readouterr().err
    with pytest.raises(SystemExit) as e:
        wp.main(["--other-binary", "no/such/omniform"])
    assert e.value.code == 2
    assert "no/such/omniform: no such binary" in capsys.readouterr().err
