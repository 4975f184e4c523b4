"""simulate against the CLI's report and CSV, bit for bit."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

import omniform
from conftest import ROOT, cli_error


@pytest.fixture(scope="module")
def rect_result(tmp_path_factory):
    """The CLI's result file for the 2x3 rectangle."""
    import subprocess

    from conftest import cli_path

    out = tmp_path_factory.mktemp("sim") / "rect.result.json"
    subprocess.run(
        [str(cli_path()), "optimize", str(ROOT / "formations/rectangle-2x3.json"), "--out", str(out)],
        check=True,
        capture_output=True,
    )
    return out


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    return header, {name: np.array([float(r[i]) for r in body]) for i, name in enumerate(header)}


CASES = [
    ("figure8", [], {}),
    (
        "circle:radius=0.3,spin=0.05",
        ["--offset", "0.05,0,0.2", "--noise", "0.001", "--seed", "3", "--kp", "2", "--ki", "0.1,0.2,0.3"],
        {"offset": (0.05, 0.0, 0.2), "noise": 0.001, "seed": 3, "kp": 2.0, "ki": [0.1, 0.2, 0.3]},
    ),
    ("line", ["--payload", "1.2", "--duration", "5", "--no-saturation"],
     {"payload": 1.2, "duration": 5.0, "saturation": False}),
    ("figure8", ["--model", "dynamic", "--duration", "3"], {"model": "dynamic", "duration": 3.0}),
]


@pytest.mark.parametrize("trajectory,args,kwargs", CASES, ids=lambda c: str(c)[:24])
def test_simulate_equals_cli(rect_result, cli, tmp_path, trajectory, args, kwargs):
    rep, series = tmp_path / "rep.json", tmp_path / "run.csv"
    proc = cli("simulate", rect_result, "--trajectory", trajectory, "--out", rep, "--csv", series, *args)
    assert proc.returncode == 0, proc.stderr
    run = omniform.simulate(omniform.Formation.load(rect_result), trajectory, **kwargs)
    assert run["report"] == json.loads(rep.read_text())
    header, columns = read_csv(series)
    assert list(run["series"]) == header
    for name in header:
        assert np.array_equal(run["series"][name], columns[name]), name


def test_simulate_takes_a_result_directly():
    r = omniform.optimize(ROOT / "formations" / "triangle.json", energy_check="none")
    run = omniform.simulate(r, "circle", duration=2.0)
    s = run["series"]
    assert len(s["t"]) == run["report"]["steps"] > 0
    assert run["report"]["bound_holds"] is True
    # Energy = Σ_steps Σω² Δt recomputed from the series.
    dt = run["report"]["settings"]["dt"]
    assert np.sum(s["sum_w2"]) * dt == pytest.approx(run["report"]["energy"], rel=1e-12)


def test_simulation_errors_carry_the_cli_messages(cli, rect_result, tmp_path):
    tri = ROOT / "formations" / "triangle.json"
    want = cli_error(cli("simulate", tri, "--trajectory", "figure8"))
    with pytest.raises(omniform.SimulationError) as err:
        omniform.simulate(tri, "figure8")
    assert str(err.value) == want
    assert isinstance(err.value, ValueError)
    with pytest.raises(omniform.SimulationError, match="trajectory: unknown trajectory"):
        omniform.simulate(rect_result, "zigzag")
    with pytest.raises(omniform.SimulationError, match="^dt: "):
        omniform.simulate(rect_result, dt=-1.0)
    with pytest.raises(omniform.SimulationError, match="kp: expected one number or three"):
        omniform.simulate(rect_result, kp=[1.0, 2.0])
    physics = tmp_path / "physics.json"
    physics.write_text('{"wheel_friction": 0.5, "colour": 1}')
    want = cli_error(cli("simulate", rect_result, "--trajectory", "line", "--model", "dynamic",
                         "--physics", physics))
    with pytest.raises(omniform.SimulationError) as err:
        omniform.simulate(rect_result, "line", model="dynamic", physics=physics)
    assert want.endswith(str(err.value)), (want, str(err.value))
    with pytest.raises(omniform.SimulationError, match="physics"):
        omniform.simulate(rect_result, "line", model="dynamic", physics={"colour": 1})
