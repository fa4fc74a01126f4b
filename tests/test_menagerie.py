"""Robots as their makers ship them: includes, torque motors, no sensors, missing meshes."""

from __future__ import annotations

import json
import re

import mujoco
import numpy as np
import pytest

from eea.cli import main
from eea.config import from_dict, load_config
from eea.cycle.problem import Problem
from eea.robot.build import robot_for
from eea.robot.simparams import SimParams
from eea.robot.start_check import start_report
from eea.robot.writes import resolve
from eea.rollout import make_engine
from eea.runs.store import read_passes

ROBOT = """<mujoco model="pup">
  <compiler angle="radian" meshdir="assets" autolimits="true"/>
  <default>
    <default class="pup">
      <geom friction="0.6" condim="1"/>
      <joint axis="0 1 0" damping="0.5"/>
      <motor ctrlrange="-4 4"/>
      <default class="visual"><geom type="mesh" contype="0" conaffinity="0" group="2"/></default>
      <default class="foot"><geom size="0.02" priority="1" condim="3" friction="0.9"/></default>
    </default>
  </default>
  <asset><mesh file="shell.obj"/></asset>
  <worldbody>
    <body name="trunk" pos="0 0 0.19" childclass="pup">
      <freejoint/>
      <inertial pos="0 0 0" mass="2" diaginertia="0.003 0.01 0.01"/>
      <geom name="trunk" type="box" size="0.12 0.06 0.03"/>
      <geom mesh="shell" class="visual"/>
      {legs}
    </body>
  </worldbody>
  <actuator>{motors}</actuator>
  <keyframe>
    <key name="home" qpos="0 0 0.19 1 0 0 0 {bent}"/>
  </keyframe>
</mujoco>
"""
LEG = """<body name="{n}_leg" pos="{x} {y} 0">
        <joint name="{n}_knee" range="-1 1"/>
        <geom type="capsule" fromto="0 0 0 0 0 -0.16" size="0.015" mass="0.2"/>
        <geom name="{n}" class="foot" pos="0 0 -0.16"/>
      </body>"""
CORNERS = {"FL": (0.1, 0.05), "FR": (0.1, -0.05), "RL": (-0.1, 0.05), "RR": (-0.1, -0.05)}
SCENE = """<mujoco model="pup scene">
  <include file="robot.xml"/>
  <worldbody><geom name="floor" type="plane" size="5 5 0.1"/></worldbody>
</mujoco>
"""
DECLARED = {
    "touch": ["FL", "FR", "RL", "RR"],
    "joint_angles": ["FL_knee", "FR_knee"],
    "orientation": "trunk",
    "servo_kp": 20.0,
    "servo_kv": 0.5,
    "servo_range": "home",
    "servo_span": 0.3,
    "start": "settle",
    "input_scale": {"FL_knee_angle": 2.0},
}


@pytest.fixture
def pup(tmp_path):
    """A Menagerie-style folder: scene.xml including robot.xml, whose mesh is not there."""
    legs = "\n      ".join(LEG.format(n=n, x=x, y=y) for n, (x, y) in CORNERS.items())
    motors = "".join(f'<motor class="pup" name="{n}" joint="{n}_knee"/>' for n in CORNERS)
    text = ROBOT.format(legs=legs, motors=motors, bent="-0.3 -0.3 0.3 0.3")  # knees in
    (tmp_path / "robot.xml").write_text(text)
    (tmp_path / "scene.xml").write_text(SCENE)
    return tmp_path


def _config(folder, estimation: dict | None = None, **robot):
    return from_dict(
        {
            "run": {"passes": 2, "threads": 1, "seed": 3},
            "exploration": {"population": 8, "generations": 2, "steps": 40, "ensemble": 1},
            "estimation": {"population": 8, "generations": 2, **(estimation or {})},
            "robot": {"mjcf": str(folder / "scene.xml"), **{**DECLARED, **robot}},
        }
    )


def test_a_scene_with_an_include_torque_motors_and_no_sensors_loads_from_the_configuration(pup):
    robot = robot_for(_config(pup))
    w, model = robot.wiring, robot.model
    assert w.sensor_names == (
        "FL_touch", "FR_touch", "RL_touch", "RR_touch", "FL_knee_angle", "FR_knee_angle", "up",
    )  # fmt: skip
    assert robot.shape.inputs == 4 + 2 + 3  # touch, two angles, the up axis's 3 components
    assert w.in_scale[4] == pytest.approx(1.0 / 2.0)  # (1 - -1) / 2 / input_scale 2
    for a, home in enumerate([-0.3, -0.3, 0.3, 0.3]):  # each motor a servo: home +- 0.3
        assert model.actuator_biastype[a] == mujoco.mjtBias.mjBIAS_AFFINE
        assert model.actuator_gainprm[a, 0] == 20.0 and model.actuator_biasprm[a, 2] == -0.5
        np.testing.assert_allclose(model.actuator_ctrlrange[a], [home - 0.3, home + 0.3])
        np.testing.assert_allclose(model.actuator_forcerange[a], [-4.0, 4.0])
    assert model.nmesh == 0 and any("visual meshes" in n for n in robot.notes)
    report = start_report(robot)  # it settles standing on its four feet under the servos
    assert set(report.touching) == {"FL_leg", "FR_leg", "RL_leg", "RR_leg"} == set(report.feet)
    assert report.touch == (1, 1, 1, 1) and report.drift < 1e-3 and not report.fell
    silent = make_engine("auto", 1).rollout(
        robot, SimParams.default(robot), np.zeros((1, robot.shape.weights)), 40
    )
    np.testing.assert_allclose(silent.sensors[0, -1, 6:], [0, 0, 1], atol=0.01)  # upright


def test_a_missing_mesh_the_physics_needs_is_refused_in_one_line(pup, tmp_path, capsys):
    text = (
        (pup / "robot.xml")
        .read_text()
        .replace('<inertial pos="0 0 0" mass="2"', '<site pos="0 0 0"')
    )
    (pup / "robot.xml").write_text(text.replace(' diaginertia="0.003 0.01 0.01"/>', "/>", 1))
    (tmp_path / "c.toml").write_text(f'[robot]\nmjcf = "{pup / "scene.xml"}"\n')
    assert main(["model", "--config", str(tmp_path / "c.toml")]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "a visual mesh is not there and the physics needs it" in err


def test_a_missing_mesh_that_collides_is_refused_in_one_line(pup, tmp_path, capsys):
    text = (pup / "robot.xml").read_text().replace('class="visual"/>', 'type="mesh"/>', 1)
    (pup / "robot.xml").write_text(text)
    (tmp_path / "c.toml").write_text(f'[robot]\nmjcf = "{pup / "scene.xml"}"\nservo_kp = 5.0\n')
    assert main(["model", "--config", str(tmp_path / "c.toml")]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "mesh 'shell.obj' is not there" in err and "collides" in err


def test_one_friction_shared_over_a_list_or_a_pattern_of_geoms(pup):
    feet = {"kind": "geom_friction", "geom": ["FL", "FR", "RL", "RR"], "range": [0.4, 1.2]}
    problem = Problem.build(_config(pup, {"parameters": [feet]}))
    (p,) = problem.space.parameters
    assert p.column == "friction_FL+FR+RL+RR" and problem.space.fields[0].name == "FL|FR|RL|RR"
    model = problem.robot.model
    writes = resolve(model, problem.space.fields)
    named = {model.geom(int(g)).name for g in writes.index}
    assert named == {"FL", "FR", "RL", "RR"} and (writes.column == 0).all()
    pattern = Problem.build(_config(pup, {"parameters": [{**feet, "geom": "?[LR]"}]}))
    assert {model.geom(int(g)).name for g in resolve(model, pattern.space.fields).index} == named
    assert not problem.notes[1:]  # the feet's own friction decides their contacts: no warning
    floor = Problem.build(_config(pup, {"parameters": [{**feet, "geom": "floor"}]}))
    (warning,) = [n for n in floor.notes if "unreachable" in n]
    assert "FL, FR, RL, RR" in warning and "higher contact priority" in warning


def test_a_friction_over_geoms_that_do_not_share_one_is_refused_in_one_line(pup, tmp_path, capsys):
    text = (pup / "robot.xml").read_text()
    (pup / "robot.xml").write_text(
        text.replace('name="FL" class="foot"', 'name="FL" class="foot" friction="0.5"')
    )
    (tmp_path / "c.toml").write_text(
        f'[robot]\nmjcf = "{pup / "scene.xml"}"\ntouch = ["FL"]\n[[estimation.parameters]]\n'
        'kind = "geom_friction"\ngeom = ["FL", "FR"]\nrange = [0.3, 1.0]\n'
    )
    assert main(["model", "--config", str(tmp_path / "c.toml")]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "needs one sliding friction shared by the geoms it names" in err


@pytest.mark.parametrize(
    ("robot_lines", "unknown", "message"),
    [
        (
            "",
            'kind = "body_mass"\nbody = "torso"\nrange = [0, 1]',
            r"body 'torso' is not in the robot's model \(its bodies: world, trunk, FL_leg",
        ),
        (
            "",
            'kind = "geom_friction"\ngeom = ["FL", "toe"]\nrange = [0, 1]',
            r"geom 'toe' is not in the robot's model \(its geoms: floor, trunk, ",
        ),
        (
            "kp = 100.0\n",
            "",
            r"config \[robot\] kp describes the built-in quadruped; with \[robot\] mjcf",
        ),
        (
            'start = "sit"\n',
            "",
            r"start must be settle or a keyframe of the file \(home\), got 'sit'",
        ),
        (
            'servo_kp = 5.0\nservo_range = "sit"\n',
            "",
            r"servo_range must be joint or a keyframe of the model \(home\)",
        ),
        (
            'touch = ["paw"]\n',
            "",
            r"\[robot\] touch: no body named 'paw' in the model; it has world, trunk",
        ),
        (
            'touch = ["FL"]\n[robot.input_scale]\nknee = 2.0\n',
            "",
            r"input_scale: no wired sensor named 'knee'",
        ),
    ],
)
def test_what_the_model_lacks_is_refused_in_one_line_naming_what_it_has(
    pup, tmp_path, capsys, robot_lines, unknown, message
):
    table = f"[[estimation.parameters]]\n{unknown}\n" if unknown else ""
    touch = "" if "touch" in robot_lines else 'touch = ["FL"]\n'  # a sensor to read
    text = f'[robot]\nmjcf = "{pup / "scene.xml"}"\n{touch}' + robot_lines + table + "\n"
    (tmp_path / "c.toml").write_text(text)
    assert main(["model", "--config", str(tmp_path / "c.toml")]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and re.search(message, err), err


def test_a_robot_lying_on_its_trunk_is_warned_of(pup, capsys, tmp_path):
    text = (pup / "robot.xml").read_text().replace('qpos="0 0 0.19', 'qpos="0 0 0.03')
    (pup / "robot.xml").write_text(text.replace("-0.3 -0.3 0.3 0.3", "-1 -1 1 1"))
    config = _config(pup, start="home", servo_kp=0.0)
    robot = robot_for(config)
    assert any("starts with its root body 'trunk' on the floor" in n for n in robot.notes)
    assert "trunk" in start_report(robot).touching


def _run(tmp_path, pup, name: str = "run"):
    cfg = tmp_path / f"{name}.toml"
    robot = "\n".join(f"{k} = {json.dumps(v)}" for k, v in DECLARED.items() if k != "input_scale")
    cfg.write_text(
        f"[run]\npasses = 2\nthreads = 1\n[exploration]\npopulation = 8\ngenerations = 2\n"
        f"steps = 40\nensemble = 1\n[estimation]\npopulation = 8\ngenerations = 2\n[robot]\n"
        f'mjcf = "{pup / "scene.xml"}"\n{robot}\n'
    )
    (tmp_path / "target.toml").write_text(
        '[[target.parameters]]\nkind = "body_mass"\nbody = "trunk"\nvalue = 0.4\n'
    )
    out = tmp_path / name
    args = ["--config", str(cfg), "--target", str(tmp_path / "target.toml"), "--quiet"]
    assert main(["run", "--out", str(out), *args]) == 0
    return out


def test_a_run_keeps_its_robot_and_a_changed_file_changes_nothing_it_does(tmp_path, pup, capsys):
    out = _run(tmp_path, pup)
    config_text = (out / "config.toml").read_text()
    assert "kp = " not in config_text.replace("servo_kp", "")  # the quadruped's fields left out
    meta = json.loads((out / "run.json").read_text())
    assert meta["physics"]["timestep"] == 0.002 and (out / "robot.xml").is_file()
    before = mujoco.MjModel.from_xml_path(str(out / "robot.xml")).body("trunk").mass[0]
    (pup / "robot.xml").write_text((pup / "robot.xml").read_text().replace('mass="2"', 'mass="4"'))
    exported = tmp_path / "estimated.xml"
    assert main(["export", str(out), "--out", str(exported)]) == 0
    truth_free = (
        read_passes(out)[-1]["mass_increase_trunk"]
        if "mass_increase_trunk" in read_passes(out)[-1]
        else 0.0
    )
    assert mujoco.MjModel.from_xml_path(str(exported)).body("trunk").mass[0] == pytest.approx(
        before + truth_free
    )
    capsys.readouterr()
    assert main(["resume", str(out), "--passes", "3", "--quiet"]) == 0  # with its own robot
    assert "the robot file of" in capsys.readouterr().err  # and says the file changed
    (pup / "robot.xml").write_text((pup / "robot.xml").read_text().replace('mass="4"', 'mass="2"'))
    again = _run(tmp_path, pup, "again")
    assert main(["resume", str(again), "--passes", "3", "--quiet"]) == 0
    assert (out / "passes.csv").read_bytes() == (again / "passes.csv").read_bytes()
    capsys.readouterr()
    (pup / "robot.xml").write_text((pup / "robot.xml").read_text().replace('mass="2"', 'mass="4"'))
    (out / "robot.xml").unlink()  # the copy gone, the file changed: refused, nothing written
    assert main(["export", str(out), "--out", str(tmp_path / "other.xml")]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "robot.xml' is gone" in err and "no longer builds" in err
    assert not (tmp_path / "other.xml").exists()


def test_a_target_value_outside_its_unknowns_range_is_refused_in_one_line(tmp_path, capsys):
    (tmp_path / "c.toml").write_text(
        '[[estimation.parameters]]\nkind = "body_mass"\nbody = "torso"\nrange = [0.0, 1.0]\n'
    )
    (tmp_path / "t.toml").write_text(
        '[[target.parameters]]\nkind = "body_mass"\nbody = "torso"\nvalue = 1.5\n'
    )
    args = ["run", "--out", str(tmp_path / "r"), "--config", str(tmp_path / "c.toml")]
    assert main([*args, "--target", str(tmp_path / "t.toml")]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "hidden body_mass of 'torso' is 1.5 kg added, outside" in err
    assert "range [0, 1]" in err and not (tmp_path / "r").exists()


def test_the_shipped_go2_runs_from_menageries_files_and_stands(capsys):
    config = load_config("examples/robots/go2/go2.toml")
    robot = robot_for(config)
    report = start_report(robot)
    assert report.touch == (1, 1, 1, 1) and report.drift < 0.01 and report.tilt < 5
    assert set(report.touching) == {"FL_calf", "FR_calf", "RL_calf", "RR_calf"}
    assert robot.shape.inputs == 4 + 8 + 3 and robot.shape.outputs == 12
    assert robot.model.opt.timestep == 0.004 and robot.health.z_min == pytest.approx(
        0.5 * report.height
    )
