"""Any robot: an MJCF file, its sensors and actuators, and unknowns declared as data."""

from __future__ import annotations

import csv
from pathlib import Path

import mujoco
import numpy as np
import pytest

from eea.cli import main
from eea.config import from_dict
from eea.cycle.estimation import estimate
from eea.cycle.problem import Problem
from eea.errors import ConfigError
from eea.outputs.export import estimated_mjcf, run_controller
from eea.robot.build import robot_for
from eea.robot.parameters import Field
from eea.robot.simparams import SimParams, estimation_space
from eea.robot.writes import changed_model
from eea.rollout import NumpyEngine, load_error, make_engine
from eea.runs.targets import SimulatedTarget, parse_target

CRAWLER = Path(__file__).parent / "data" / "crawler.xml"
"""12 inputs (touch, jointpos, jointvel, gyro x 3, accelerometer x 3, framepos x 3) from
6 sensors, 2 actuators (a position servo and a motor)."""
needs_c = pytest.mark.skipif(bool(load_error()), reason=f"compiled engine: {load_error()}")
ENGINES = ["numpy"] + ([] if load_error() else ["c"])

UNKNOWNS = [
    {"kind": "body_mass", "body": "base", "range": [0.0, 1.0]},
    {"kind": "geom_friction", "geom": "*", "range": [0.2, 1.5]},
    {"kind": "actuator_gain", "actuator": "swing", "range": [0.5, 2.0]},
    {"kind": "sensor_lag", "sensor": "swing", "range": [0, 5]},
]


def crawler(**robot: object):
    return from_dict(
        {
            "run": {"threads": 1},
            "exploration": {"population": 8, "generations": 2, "steps": 50},
            "estimation": {"population": 8, "generations": 2, "header": 40},
            "robot": {"mjcf": str(CRAWLER), **robot},
        }
    )


@pytest.fixture(scope="module")
def robot():
    return robot_for(crawler())


def test_the_network_is_sized_from_the_robot(robot):
    w = robot.wiring
    assert w.sensor_names == ("tip", "swing", "wag", "gyro", "accel", "where")
    assert (w.n_inputs, w.n_outputs, w.n_sensors) == (12, 2, 6)
    assert robot.shape.weights == 3 * 12 + 3 + 9 + 2 * 3 + 2
    np.testing.assert_array_equal(w.in_sensor, [0, 1, 2, 3, 3, 3, 4, 4, 4, 5, 5, 5])
    # jointpos: the joint's range (-60..60 degrees) onto [-1, 1]; servo ctrlrange -1..1
    assert w.in_offset[1] == 0.0 and w.in_scale[1] == pytest.approx(np.pi / 3)
    np.testing.assert_array_equal(w.act_half, [1.0, 1.0])
    # without declared unknowns: every body's mass and every sensor's lag, named
    space = estimation_space(crawler(), robot)
    assert space.names == (
        "mass_increase_base",
        "mass_increase_leg",
        "mass_increase_tail",
        *(f"lag_{s}" for s in w.sensor_names),
    )


@needs_c
def test_both_engines_agree_on_a_robot_with_other_sizes(robot):
    rng = np.random.default_rng(3)
    fields = (
        Field("geom_friction", "*"),
        Field("actuator_gain", "swing"),
        Field("actuator_gain", "wag"),
    )
    fields += (Field("actuator_force_limit", "swing"), Field("joint_damping", "wag"))
    fields += (Field("body_mass", "leg"), Field("joint_armature", "swing"))
    fields += (Field("joint_frictionloss", "wag"), Field("servo_kv", "swing"))
    fields += (Field("geom_solref", "*"),)
    values = np.column_stack(
        [rng.uniform(0.3, 1.2, 6), rng.uniform(0.5, 2, 6), rng.uniform(0.5, 2, 6)]
        + [rng.uniform(1, 3, 6), rng.uniform(0, 0.2, 6), rng.uniform(0.1, 0.5, 6)]
        + [rng.uniform(0, 0.01, 6), rng.uniform(0, 0.05, 6), rng.uniform(0, 0.3, 6)]
        + [rng.uniform(0.01, 0.05, 6)]
    )
    sims = SimParams(values, rng.integers(0, 6, (6, 6)), fields)
    controllers = rng.uniform(-1, 1, (6, robot.shape.weights))
    a = make_engine("c", 2).rollout(robot, sims, controllers, 50)
    b = NumpyEngine(1).rollout(robot, sims, controllers, 50)
    assert a.sensors.shape == (6, 50, 12) and a.motors.shape == (6, 50, 2)
    np.testing.assert_allclose(a.sensors, b.sensors, atol=1e-9, rtol=0)
    np.testing.assert_allclose(a.com, b.com, atol=1e-9, rtol=0)
    np.testing.assert_array_equal(a.unstable, b.unstable)


@pytest.mark.parametrize(
    ("field", "value", "changed"),
    [
        (Field("body_mass", "leg"), 0.7, {"body_mass", "body_inertia"}),
        (Field("geom_friction", "leg"), 0.4, {"geom_friction"}),
        (Field("geom_friction", "*"), 0.4, {"geom_friction"}),
        (Field("actuator_gain", "swing"), 1.5, {"actuator_gainprm", "actuator_biasprm"}),
        (Field("actuator_gain", "wag"), 1.5, {"actuator_gear"}),
        (
            Field("actuator_force_limit", "wag"),
            0.2,
            {"actuator_forcerange", "actuator_forcelimited"},
        ),
        (Field("joint_damping", "swing"), 0.3, {"dof_damping"}),
        (Field("joint_armature", "swing"), 0.004, {"dof_armature"}),
        (Field("joint_frictionloss", "wag"), 0.02, {"dof_frictionloss"}),
        (Field("servo_kv", "swing"), 0.2, {"actuator_biasprm"}),
        (Field("geom_solref", "*"), 0.03, {"geom_solref"}),
    ],
)
def test_every_parameter_kind_changes_exactly_the_field_it_names(robot, field, value, changed):
    base = robot.model
    model = changed_model(base, (field,), np.array([value]))
    constants = {"body_subtreemass", "dof_invweight0", "body_invweight0", "actuator_acc0"}
    constants |= {"tendon_invweight0", "actuator_length0", "stat_meaninertia", "dof_M0"}
    differ = set()
    for name in dir(base):
        a = getattr(base, name, None)
        if (
            isinstance(a, np.ndarray)
            and a.dtype != object
            and not np.array_equal(a, getattr(model, name), equal_nan=True)
        ):
            differ.add(name)
    assert changed <= differ and differ - changed <= constants
    i = {
        "body_mass": lambda: base.body("leg").id,
        "geom_friction": lambda: base.geom(field.name).id if field.name != "*" else slice(None),
        "actuator_gain": lambda: base.actuator(field.name).id,
        "actuator_force_limit": lambda: base.actuator(field.name).id,
        "joint_damping": lambda: base.joint(field.name).dofadr[0],
        "joint_armature": lambda: base.joint(field.name).dofadr[0],
        "joint_frictionloss": lambda: base.joint(field.name).dofadr[0],
        "servo_kv": lambda: base.actuator(field.name).id,
        "geom_solref": lambda: slice(None),
    }[field.kind]()
    if field.kind == "body_mass":
        assert model.body_mass[i] == value
        np.testing.assert_array_equal(
            model.body_inertia[i], base.body_inertia[i] * (value / base.body_mass[i])
        )
    elif field.kind == "geom_friction":
        np.testing.assert_array_equal(np.atleast_2d(model.geom_friction[i])[:, 0], value)
        np.testing.assert_array_equal(model.geom_friction[i, 1:], base.geom_friction[i, 1:])
    elif field.kind == "actuator_gain" and field.name == "swing":  # a position servo: kp
        assert (
            model.actuator_gainprm[i, 0] == 4.0 * value
            and model.actuator_biasprm[i, 1] == -4.0 * value
        )
        assert model.actuator_biasprm[i, 2] == base.actuator_biasprm[i, 2]  # kv kept
    elif field.kind == "actuator_gain":  # a motor: the gear
        assert model.actuator_gear[i, 0] == 0.3 * value
    elif field.kind == "actuator_force_limit":
        np.testing.assert_array_equal(model.actuator_forcerange[i], [-value, value])
        assert model.actuator_forcelimited[i] == 1
    elif field.kind == "servo_kv":
        assert model.actuator_biasprm[i, 2] == -value
        assert model.actuator_biasprm[i, 1] == base.actuator_biasprm[i, 1]  # kp kept
    elif field.kind == "geom_solref":
        np.testing.assert_array_equal(model.geom_solref[i, 0], value)
        np.testing.assert_array_equal(model.geom_solref[i, 1], base.geom_solref[i, 1])
    else:
        table = {"joint_armature": "dof_armature", "joint_frictionloss": "dof_frictionloss"}
        assert getattr(model, table.get(field.kind, "dof_damping"))[i] == value


@needs_c
def test_export_writes_every_kind_and_retraces_the_engine(robot):
    fields = (
        Field("body_mass", "tail"),
        Field("geom_friction", "*"),
        Field("actuator_gain", "swing"),
        Field("actuator_gain", "wag"),
        Field("actuator_force_limit", "swing"),
        Field("joint_damping", "wag"),
        Field("joint_armature", "swing"),
        Field("joint_frictionloss", "wag"),
        Field("servo_kv", "swing"),
        Field("geom_solref", "*"),
    )
    values = [0.25, 0.55, 1.3, 0.7, 2.5, 0.11, 0.004, 0.03, 0.15, 0.025]
    sim = SimParams(np.array([values]), np.array([[2, 1, 0, 3, 0, 1]]), fields)
    controller = np.random.default_rng(5).uniform(-1, 1, (1, robot.shape.weights))
    expected = make_engine("c", 1).rollout(robot, sim, controller, 60)
    model = mujoco.MjModel.from_xml_string(estimated_mjcf(robot, sim, "test"))
    engine_model = sim.model(robot)
    for name in ("body_mass", "body_inertia", "geom_friction", "actuator_gainprm"):
        np.testing.assert_array_equal(getattr(model, name), getattr(engine_model, name))
    for name in ("actuator_biasprm", "actuator_gear", "actuator_forcerange", "dof_damping"):
        np.testing.assert_array_equal(getattr(model, name), getattr(engine_model, name))
    for name in ("dof_armature", "dof_frictionloss", "geom_solref"):
        np.testing.assert_array_equal(getattr(model, name), getattr(engine_model, name))
    com = run_controller(model, controller[0], sim.lags[0], 60, robot.spec.substeps)
    np.testing.assert_array_equal(com, expected.com[0])


@pytest.mark.parametrize(
    "drive, optimizer, evaluations",
    [("closed_loop", "multistart", 315), ("replay", "multistart", 315)],  # paper's loop; default
)
def test_a_hidden_friction_and_gain_are_recovered(robot, drive, optimizer, evaluations):
    """Known answer: friction 0.6 and servo gain x1.4, from 3 trials, 315 evaluations."""
    hidden = [
        {"kind": "geom_friction", "geom": "*", "value": 0.6},
        {"kind": "actuator_gain", "actuator": "swing", "value": 1.4},
    ]
    found, (friction, gain) = _recovered(UNKNOWNS[1:3], hidden, optimizer=optimizer, drive=drive)
    assert found.evaluations == evaluations
    assert abs(friction - 0.6) < 0.05 and abs(gain - 1.4) < 0.05  # ranges 1.3 and 1.5 wide


def _recovered(unknowns: list[dict], hidden: list[dict], **estimation: object):
    """The crawler's estimate from 3 trials of a target with ``hidden`` values.

    Returns:
        (the search's result, (p,) its decoded values).
    """
    est = {"population": 20, "generations": 20, "header": 40, **estimation}
    config = from_dict(
        {
            "run": {"threads": 1},
            "estimation": {**est, "parameters": unknowns},
            "robot": {"mjcf": str(CRAWLER), "sensors": ["tip", "swing", "wag", "gyro", "where"]},
        }
    )
    bot = robot_for(config)
    engine = make_engine("auto", 1)
    spec = parse_target({"target": {"parameters": hidden}}, "hidden")
    target = SimulatedTarget(bot, spec, engine)
    rng = np.random.default_rng(1)
    recordings = [target.trial(rng.uniform(-1, 1, bot.shape.weights), 80) for _ in range(3)]
    found = estimate(Problem.build(config, bot), engine, recordings, np.random.default_rng(0))
    return found, estimation_space(config, bot).decode(found.genome)[0]


def _config_file(tmp_path, robot_lines: str = "", unknowns: list[dict] | None = None) -> Path:
    (tmp_path / "robot.xml").write_text(CRAWLER.read_text())
    lines = [
        "[run]\npasses = 2\nthreads = 1\n",
        "[exploration]\npopulation = 8\ngenerations = 2\nsteps = 50\n",
        "[estimation]\npopulation = 8\ngenerations = 2\nheader = 30\n",
        f'[robot]\nmjcf = "robot.xml"\n{robot_lines}\n',
    ]
    for u in unknowns if unknowns is not None else UNKNOWNS:
        key = next(k for k in u if k not in ("kind", "range"))
        lines.append(
            f'[[estimation.parameters]]\nkind = "{u["kind"]}"\n{key} = "{u[key]}"\n'
            f"range = {u['range']}\n"
        )
    path = tmp_path / "crawler.toml"
    path.write_text("".join(lines))
    return path


HIDDEN = """[target]
[[target.parameters]]
kind = "geom_friction"
geom = "*"
value = 0.7
[[target.parameters]]
kind = "actuator_gain"
actuator = "swing"
value = 1.3
[[target.parameters]]
kind = "joint_damping"
joint = "wag"
value = 0.1
"""


@pytest.mark.parametrize("engine", ENGINES)
def test_an_mjcf_robot_runs_end_to_end(tmp_path, engine):
    config = _config_file(tmp_path)  # a relative mjcf path: next to the configuration
    (tmp_path / "hidden.toml").write_text(HIDDEN)
    out = tmp_path / "run"
    args = [
        "run",
        "--out",
        str(out),
        "--config",
        str(config),
        "--target",
        str(tmp_path / "hidden.toml"),
    ]
    assert main([*args, "--engine", engine, "--quiet"]) == 0
    with open(out / "passes.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 2
    names = ["mass_increase_base", "friction_all", "gain_swing", "lag_swing"]
    for row in rows:
        for name, u in zip(names, UNKNOWNS):
            assert u["range"][0] <= float(row[name]) <= u["range"][1]
            assert np.isfinite(float(row[f"{name}_sd"]))
        assert np.isfinite(float(row["target_distance"]))
    # the recorded configuration names the file absolutely, so the run resumes anywhere
    assert str((tmp_path / "robot.xml").resolve()) in (out / "config.toml").read_text()
    assert "joint_damping" in (out / "truth.toml").read_text()  # an unmodelled difference
    assert main(["estimate", str(out), "--json"]) == 0


@pytest.mark.parametrize(
    ("robot_lines", "unknowns", "message"),
    [
        ('sensors = ["tip", "nose"]', [], "config [robot] sensors: no sensor named 'nose'"),
        ('actuators = ["swing", "fin"]', [], "config [robot] actuators: no actuator named 'fin'"),
        ('forward = "up"', [], "config [robot] forward must be one of x, y, z"),
        ('start = "crouch"', [], "config [robot] start must be settle or a keyframe"),
        ("", [{"kind": "body_mass", "body": "nope", "range": [0, 1]}], "body 'nope' is not in"),
        ("", [{"kind": "sensor_lag", "sensor": "nope", "range": [0, 3]}], "sensor 'nope' is not"),
        ("", [{"kind": "geom_friction", "geom": "base", "range": [1.5, 0.5]}], "low <= high"),
        ("", [{"kind": "joint_damping", "joint": "swing", "range": [-1, 1]}], "must lie in [0"),
        ("", [{"kind": "wheel_radius", "body": "base", "range": [0, 1]}], "kind must be one of"),
        ("", [{"kind": "servo_kv", "actuator": "wag", "range": [0, 1]}], "'wag' is not a position"),
        ("", [{"kind": "geom_solref", "geom": "*", "range": [0, 0.1]}], "must lie in [0.0001"),
        ("", [{"kind": "body_length", "body": "base", "range": [0.5, 1]}], "no segment to short"),
        ("", [{"kind": "body_length", "body": "leg", "range": [0.5, 2]}], "must lie in [0.05, 1]"),
    ],
)
def test_bad_robot_descriptions_get_one_line(tmp_path, capsys, robot_lines, unknowns, message):
    config = _config_file(tmp_path, robot_lines, unknowns)
    out = tmp_path / "run"
    assert main(["run", "--out", str(out), "--config", str(config), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1
    assert not out.exists()  # nothing written


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (
            ('<touch name="tip" site="tip"/>', '<velocimeter name="tip" site="tip"/>'),
            "unsupported kind",
        ),
        (('kp="4" ctrlrange="-1 1"', 'kp="4"'), "has no ctrlrange"),
        (('range="-45 45" damping', 'limited="false" damping'), None),  # the jointvel is fine
        (('range="-60 60" damping', 'limited="false" damping'), "without a range"),
        (('<freejoint name="root"/>', ""), None),  # the root: the world's first child with joints
    ],
)
def test_bad_mjcf_files_get_one_line(tmp_path, capsys, edit, message):
    config = _config_file(tmp_path, unknowns=[])
    xml = tmp_path / "robot.xml"
    old, new = edit
    assert old in xml.read_text()
    xml.write_text(xml.read_text().replace(old, new))
    if message is None:
        assert main(["model", "--config", str(config)]) == 0
        assert "<mujoco" in capsys.readouterr().out
        return
    assert main(["run", "--out", str(tmp_path / "run"), "--config", str(config), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert (
        message in err
        and len(err.splitlines()) == 1
        and err.startswith("eea: error: config [robot]")
    )


def test_friction_of_every_geom_needs_one_shared_value(tmp_path, capsys):
    unknowns = [{"kind": "geom_friction", "geom": "*", "range": [0.2, 1.5]}]
    config = _config_file(tmp_path, unknowns=unknowns)
    xml = tmp_path / "robot.xml"
    xml.write_text(xml.read_text().replace('size="10 10 0.1"', 'size="10 10 0.1" friction="0.5"'))
    assert main(["run", "--out", str(tmp_path / "run"), "--config", str(config), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert "one sliding friction shared by the geoms it names" in err and len(err.splitlines()) == 1


def test_the_shipped_ant_example_fits_its_robot():
    from eea.config import load_config
    from eea.runs.targets import load_target

    here = Path(__file__).parents[1] / "examples" / "robots" / "ant"
    config = load_config(here / "ant.toml")
    ant = robot_for(config)
    assert (ant.shape.inputs, ant.shape.outputs, ant.shape.weights) == (12, 8, 80)
    space = estimation_space(config, ant)
    kinds = {p.kind for p in space.parameters}
    assert len(kinds - {"sensor_lag"}) >= 3
    truth = load_target(str(here / "target.toml")).truth(ant, space)
    np.testing.assert_array_equal(truth, [0.4, 0.7, 0.8, 2.0, 4.0])
    sim = load_target(str(here / "target.toml")).simulator(ant)
    assert Field("actuator_gain", "hip_3") in sim.fields  # the unmodelled difference
    result = make_engine("auto", 1).rollout(ant, sim, np.zeros((1, ant.shape.weights)), 20)
    assert not result.unstable.any()


def test_the_shipped_go1_example_has_the_real_robots_masses_and_stands_still():
    from eea.config import load_config
    from eea.cycle.metrics import forward_distance
    from eea.runs.targets import load_target

    here = Path(__file__).parents[1] / "examples" / "robots" / "go1"
    config = load_config(here / "go1.toml")
    go1 = robot_for(config)
    assert (go1.shape.inputs, go1.shape.outputs) == (12, 12)
    assert go1.model.body_subtreemass[1] == pytest.approx(5.204 + 4 * (0.68 + 1.009 + 0.196))
    space = estimation_space(config, go1)
    assert {p.kind for p in space.parameters} == {
        "body_mass", "geom_friction", "actuator_gain", "joint_damping", "sensor_lag"
    }  # fmt: skip
    truth = load_target(str(here / "target.toml")).truth(go1, space)
    np.testing.assert_array_equal(truth, [1.5, 0.6, 0.7, 3.5, 3.0])
    # a silent network commands the centre of every control range: the standing pose
    engine = make_engine("auto", 1)
    still = engine.rollout(
        go1, space.simulators(space.encode(truth)), np.zeros((1, go1.shape.weights)), 250
    )
    assert not still.unstable.any()
    assert abs(float(forward_distance(still.com[0], go1.forward))) < 0.03  # 2 s, no walk
    assert still.com[0, -1, 2] > 0.15  # still on its feet
    assert (still.sensors[0, -1, :4] == 1).all()  # every foot on the ground


def test_an_mjcf_run_killed_after_a_pass_resumes_to_the_same_files(tmp_path):
    from tests.helpers import eea, killed_run

    config = _config_file(tmp_path)
    (tmp_path / "hidden.toml").write_text(HIDDEN)
    args = ["--config", str(config), "--target", str(tmp_path / "hidden.toml")]
    killed_run("written:1", "--out", str(tmp_path / "a"), *args)
    assert eea("resume", str(tmp_path / "a"), "--quiet").returncode == 0
    assert main(["run", "--out", str(tmp_path / "b"), *args, "--quiet"]) == 0
    assert (tmp_path / "a" / "passes.csv").read_text() == (
        tmp_path / "b" / "passes.csv"
    ).read_text()


PLANAR = """<mujoco model="planar">
  <option timestep="0.01"/>
  <worldbody>
    <geom name="floor" type="plane" size="10 10 0.1"/>
    <body name="marker" pos="0 2 0.5"><geom type="sphere" size="0.05" contype="0"/></body>
    <body name="torso" pos="0 0 0.3">
      <joint name="rootx" type="slide" axis="1 0 0"/>
      <joint name="rootz" type="slide" axis="0 0 1"/>
      <joint name="rooty" type="hinge" axis="0 1 0"/>
      <geom name="torso" type="capsule" fromto="-0.2 0 0 0.2 0 0" size="0.05" mass="2"/>
      <body name="leg" pos="0.2 0 0">
        <joint name="hip" type="hinge" axis="0 1 0" range="-1 1"/>
        <geom name="leg" type="capsule" fromto="0 0 0 0 0 -0.25" size="0.04" mass="0.5"/>
      </body>
    </body>
  </worldbody>
  <actuator><position name="hip" joint="hip" kp="20" ctrlrange="-1 1"/></actuator>
  <sensor><jointpos name="hip" joint="hip"/></sensor>
</mujoco>
"""


def test_a_planar_walker_is_measured_at_its_sliding_root(tmp_path, capsys):
    # No free joint: the robot is the worldbody's first child whose subtree has joints (the
    # torso, which slides and hinges), not the fixed marker before it, and `eea model`
    # says which body the fitness measures.
    (tmp_path / "planar.xml").write_text(PLANAR)
    (tmp_path / "c.toml").write_text('[robot]\nmjcf = "planar.xml"\n')
    config = from_dict({"robot": {"mjcf": str(tmp_path / "planar.xml")}})
    robot = robot_for(config)
    assert robot.model.body(robot.wiring.root).name == "torso"
    assert main(["model", "--config", str(tmp_path / "c.toml")]) == 0
    captured = capsys.readouterr()
    assert "<mujoco" in captured.out and "eea: fitness:" not in captured.out
    assert "+x displacement of the centre of mass of body 'torso'" in captured.err


def test_a_model_without_joints_is_refused_in_one_line(tmp_path, capsys):
    still = """<mujoco model="still">
  <worldbody>
    <geom name="floor" type="plane" size="10 10 0.1"/>
    <body name="block" pos="0 0 0.3">
      <site name="s"/><geom name="block" type="box" size="0.1 0.1 0.1" mass="1"/>
    </body>
  </worldbody>
  <actuator><motor name="m" site="s" gear="1 0 0 0 0 0" ctrlrange="-1 1"/></actuator>
  <sensor><touch name="t" site="s"/></sensor>
</mujoco>
"""
    (tmp_path / "still.xml").write_text(still)
    (tmp_path / "c.toml").write_text('[robot]\nmjcf = "still.xml"\n')
    assert main(["model", "--config", str(tmp_path / "c.toml")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("eea: error: config [robot] root: the model has no joints")
    assert len(err.splitlines()) == 1


def test_a_hidden_armature_and_servo_damping_are_recovered_from_their_declared_kinds(robot):
    """Known answer (the kinds since 0.25.0): armature 0.006 and kv 0.3, from 3 trials."""
    unknowns = [
        {"kind": "joint_armature", "joint": "swing", "range": [0.0, 0.02]},
        {"kind": "servo_kv", "actuator": "swing", "range": [0.0, 1.0]},
    ]
    hidden = [
        {"kind": "joint_armature", "joint": "swing", "value": 0.006},
        {"kind": "servo_kv", "actuator": "swing", "value": 0.3},
    ]
    _, (armature, kv) = _recovered(unknowns, hidden)
    assert abs(armature - 0.006) < 0.001 and abs(kv - 0.3) < 0.05  # ranges 0.02 and 1 wide


def test_a_target_contact_time_constant_of_zero_is_refused_in_one_line():
    table = {"parameters": [{"kind": "geom_solref", "geom": "*", "value": 0.0}]}
    with pytest.raises(
        ConfigError, match=r"value must be a finite number in \[0.0001, 10\], got 0.0"
    ):
        parse_target({"target": table}, "t.toml")
