"""Formation construction and conversion, and errors with the CLI's messages."""

from __future__ import annotations

import json

import numpy as np
import pytest

import omniform
from conftest import FORMATIONS, ROOT, cli_error

BAD = sorted((ROOT / "tests" / "data" / "bad").glob("*.json"))


@pytest.mark.parametrize("path", FORMATIONS, ids=lambda p: p.stem)
def test_load_round_trips_through_dict(path):
    f = omniform.Formation.load(path)
    g = omniform.Formation.from_dict(f.to_dict())
    assert g.to_dict() == f.to_dict()
    assert np.array_equal(g.positions, f.positions)
    assert f.positions.shape == (len(f), 2)
    assert f.source == str(path)
    assert all(0 <= i < j < len(f) for i, j in f.docks)


def test_positions_are_in_the_structure_frame():
    f = omniform.Formation.load(ROOT / "formations" / "triangle.json")
    raw = json.loads((ROOT / "formations" / "triangle.json").read_text())
    xy = np.array([[m["x"], m["y"]] for m in raw["modules"]])
    assert np.array_equal(f.positions, xy - xy.mean(axis=0))
    assert f.ids == ["m0", "m1", "m2"]
    assert f.docks == [(0, 1), (0, 2), (1, 2)]
    assert f.headings is None


def test_from_positions_infers_docks_and_keeps_radius():
    xy = np.array([[0.0, 0.0], [0.1, 0.0], [0.2, 0.0], [0.1, 0.1]])
    f = omniform.Formation.from_positions(xy, wheel_radius=0.03, name="tee")
    assert f.name == "tee" and f.wheel_radius == 0.03 and f.module_diameter == 0.1
    assert sorted(f.docks) == [(0, 1), (1, 2), (1, 3)]
    r = omniform.optimize(f, energy_check="none")
    assert r.formation.to_dict()["wheel_radius"] == 0.03
    h = f.with_headings(r.headings)
    assert np.array_equal(h.headings, r.headings)


@pytest.mark.parametrize("path", BAD, ids=lambda p: p.stem)
def test_bad_files_raise_the_cli_message(path, cli):
    want = cli_error(cli("optimize", path.relative_to(ROOT)))
    with pytest.raises(omniform.FormationError) as err:
        omniform.Formation.load(path.relative_to(ROOT))
    assert isinstance(err.value, ValueError)
    assert str(err.value) == want


def test_missing_file_names_it_and_the_os_reason_as_the_cli_does(cli):
    want = cli_error(cli("optimize", "nowhere.json"))
    assert "No such file or directory" in want
    with pytest.raises(omniform.FormationError) as err:
        omniform.Formation.load("nowhere.json")
    assert str(err.value) == want


def test_bad_dicts_and_positions_name_the_field():
    with pytest.raises(omniform.FormationError, match=r"<dict>: field `modules\[2\]"):
        omniform.Formation.from_dict(
            {"modules": [{"x": 0, "y": 0}, {"x": 0.1, "y": 0}, {"x": 0.2, "y": 0, "colour": 1}]}
        )
    with pytest.raises(omniform.FormationError, match="field `modules`"):
        omniform.Formation.from_positions([[0.0, 0.0], [0.1, 0.0]])
    with pytest.raises(omniform.FormationError, match="field `wheel_radius`"):
        omniform.Formation.from_positions([[0, 0], [0.1, 0], [0.2, 0]], wheel_radius=-1.0)
    with pytest.raises(ValueError, match="has 3 modules but 2 headings"):
        omniform.Formation.from_positions([[0, 0], [0.1, 0], [0.2, 0]]).with_headings([0, 1])
