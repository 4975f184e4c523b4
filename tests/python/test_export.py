"""omniform export in the consumers people use: every shipped formation's MJCF in MuJoCo, its URDF
in PyBullet and in MuJoCo's URDF import; loaded, stepped and driven with Ω = M V so that a wheel
turned by 90°, a sign flip or a wrong radius shows as a wrong move (loading alone would not)."""

from __future__ import annotations

import json
import subprocess

import numpy as np
import pytest

import omniform
from conftest import FORMATIONS, ROOT, cli_path
from engines import (
    TWISTS,
    MujocoRun,
    PybulletRun,
    drive_segments,
    engine,
    kinematic_errors,
)

# Displacement and rotation within 5 % of the command (the issue's bar); measured worst cases are
# in README ("Use the structure in your simulator").
TOLERANCE = 0.05


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    """name → (Result, MJCF path, URDF path) for every shipped formation."""
    out = {}
    tmp = tmp_path_factory.mktemp("export")
    for path in FORMATIONS:
        result = omniform.optimize(str(path), energy_check="none")
        mjcf, urdf = tmp / f"{path.stem}.xml", tmp / f"{path.stem}.urdf"
        result.export("mjcf", mjcf)
        text = result.export("urdf", urdf)
        assert urdf.read_text() == text
        out[path.stem] = (result, mjcf, urdf)
    return out


def test_the_python_export_is_the_cli_export(exported, tmp_path):
    result, mjcf, urdf = exported["rectangle-2x3"]
    saved = tmp_path / "rect.result.json"
    result.save(saved)
    for fmt, path in (("mjcf", mjcf), ("urdf", urdf)):
        cli = subprocess.run(
            [str(cli_path()), "export", str(saved), "--format", fmt],
            capture_output=True,
            text=True,
            cwd=ROOT,
        )
        assert cli.returncode == 0, cli.stderr
        assert cli.stdout == path.read_text()


def test_export_errors_name_what_is_wrong(exported):
    result = exported["triangle"][0]
    with pytest.raises(omniform.OmniformError, match="format"):
        result.export("sdf")
    with pytest.raises(omniform.OmniformError, match="actuator"):
        result.export("mjcf", actuator="torque")
    with pytest.raises(omniform.OmniformError, match="wheel_friction"):
        result.export("mjcf", physics={"wheel_friction": -1})


@pytest.mark.parametrize("name", [p.stem for p in FORMATIONS])
def test_mjcf_loads_steps_and_moves_as_commanded_in_mujoco(exported, name):
    result, mjcf, _ = exported[name]
    run = MujocoRun(mjcf)
    n = len(result.headings)
    assert run.model.nu == n
    ids = result.formation.ids
    # The file reads back: positions and headings from its custom numerics give M.
    positions = np.array([run.numeric(f"{i}_position") for i in ids])
    headings = np.array([run.numeric(f"{i}_heading")[0] for i in ids])
    assert np.array_equal(headings, result.headings)
    np.testing.assert_allclose(positions, result.formation.positions, atol=1e-15)
    matrix = omniform.kinematic_matrix(positions, headings, result.formation.wheel_radius)
    run.step(1.0)
    assert run.finite(), "NaN after 1 s at rest"
    order = [run.actuator(f"{i}_wheel") for i in ids]

    def command(speeds):
        run.data.ctrl[order] = speeds

    moves = drive_segments(command, run.step, run.pose, matrix)
    assert run.finite()
    errors = kinematic_errors(moves)
    assert max(errors) < TOLERANCE, f"{name}: relative errors {errors} for {TWISTS}: {moves}"
    # The sensors read the wheel speeds the servos reach.
    speeds = matrix @ np.array(TWISTS[0])
    command(speeds)
    run.step(0.5)
    run.mj.mj_forward(run.model, run.data)
    for i, want in zip(ids, speeds):
        sensor = run.data.sensor(f"{i}_wheel_speed").data[0]
        assert sensor == run.joint_speed(f"{i}_wheel")
        assert abs(sensor - want) < 0.02 * np.abs(speeds).max(), (i, sensor, want)


# The line of four has all its wheels on one line and stands on its anti-tip casters; with the
# URDF's stiffer former contact (2·10⁴ N/m) the rollers' phase set its wheel loads and it drifted
# 5 mm along the line in the sideways move (6.1 %). It is held to the same 5 % as the others.
@pytest.mark.parametrize("name", [p.stem for p in FORMATIONS])
def test_urdf_loads_in_pybullet_and_moves_as_commanded(exported, name):
    result, _, urdf = exported[name]
    run = PybulletRun(urdf)
    try:
        n = len(result.headings)
        ids = result.formation.ids
        assert sorted(run.wheels) == sorted(f"{i}_wheel" for i in ids)
        assert run.revolute == n * 9, "one wheel joint and eight roller joints per module"
        matrix = omniform.kinematic_matrix(
            result.formation.positions, result.headings, result.formation.wheel_radius
        )
        run.step(0.5)

        def command(speeds):
            run.command({f"{i}_wheel": w for i, w in zip(ids, speeds)})

        moves = drive_segments(command, run.step, run.pose, matrix)
        errors = kinematic_errors(moves)
        assert max(errors) < TOLERANCE, f"{name}: relative errors {errors}: {moves}"
    finally:
        run.close()


@pytest.mark.parametrize("name", [p.stem for p in FORMATIONS])
def test_urdf_compiles_in_mujoco(exported, name):
    mujoco = engine("mujoco")
    result, _, urdf = exported[name]
    model = mujoco.MjModel.from_xml_path(str(urdf))
    n = len(result.headings)
    hinges = [
        mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j)
        for j in range(model.njnt)
        if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE
    ]
    assert len(hinges) == 9 * n
    assert sum(h.endswith("_wheel") for h in hinges) == n
    data = mujoco.MjData(model)
    mujoco.mj_step(model, data)
    assert np.all(np.isfinite(data.qpos))


def test_motor_actuators_are_the_dc_model(exported):
    """Under --actuator motor the command is a voltage: at a constant U the wheel spins up to the
    dynamic model's no-load speed η G k_t U / (η G² k_t k_e + b R_a) (≈ 32 rpm at 6 V)."""
    mujoco = engine("mujoco")
    result = exported["triangle"][0]
    path = ROOT / "target" / "tri-motor.xml"
    result.export("mjcf", path, actuator="motor")
    model = mujoco.MjModel.from_xml_path(str(path))
    data = mujoco.MjData(model)
    # Lift the structure off the floor (no load): the wheels run free.
    data.qpos[2] = 0.1
    model.opt.gravity[:] = 0.0
    data.ctrl[:] = 6.0
    for _ in range(int(2.0 / model.opt.timestep)):
        mujoco.mj_step(model, data)
    speeds = [data.sensor(f"{i}_wheel_speed").data[0] for i in result.formation.ids]
    s = {"eta": 0.33, "g": 1000.0, "kt": 1.68e-3, "ra": 3.75, "b": 0.0165}
    per_volt = s["eta"] * s["g"] * s["kt"] / s["ra"]
    no_load = per_volt * 6.0 / (per_volt * s["g"] * s["kt"] + s["b"])
    np.testing.assert_allclose(speeds, no_load, rtol=1e-3)
    assert abs(no_load * 60 / (2 * np.pi) - 32.0) < 1.0
    path.unlink()


def test_the_result_file_and_the_mjcf_agree_on_every_module(exported):
    result, mjcf, _ = exported["hexagon-cage"]
    doc = result.to_dict()
    text = mjcf.read_text()
    for m in doc["modules"]:
        assert f'name="{m["id"]}_wheel"' in text
    assert json.loads(result.to_json()) == doc


def test_the_readme_snippet_runs_and_moves_the_structure(tmp_path, monkeypatch):
    """README's "Use the structure in your simulator" Python block, run as written."""
    engine("mujoco")
    text = (ROOT / "README.md").read_text()
    section = text[text.index("## Use the structure in your simulator") :]
    code = section[section.index("```python\n") + 10 :]
    code = code[: code.index("```")]
    (tmp_path / "formations").symlink_to(ROOT / "formations")
    monkeypatch.chdir(tmp_path)
    ns: dict = {}
    exec(compile(code, "README.md", "exec"), ns)
    moved = ns["data"].qpos[:2]
    assert abs(moved[0] - 0.1) < 0.005 and abs(moved[1]) < 0.005, moved
