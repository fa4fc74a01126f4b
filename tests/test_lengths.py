"""``body_length``: a leg lost or shortened, written by both engines and by export."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest

from eea.config import Config, from_dict
from eea.cycle.diagnosis import diagnose, library
from eea.errors import ConfigError
from eea.outputs.export import estimated_mjcf, run_controller
from eea.robot.build import robot_for
from eea.robot.parameters import Field
from eea.robot.simparams import SimParams
from eea.robot.stretch import length_writes
from eea.robot.writes import changed_model
from eea.rollout import NumpyEngine, load_error, make_engine
from eea.runs.targets import parse_target
from tests.helpers import damaged_trials

needs_c = pytest.mark.skipif(bool(load_error()), reason=f"compiled engine: {load_error()}")
GO1 = Path(__file__).parents[1] / "examples" / "robots" / "go1" / "go1.xml"

SHIN = """<mujoco>
  <worldbody>
    <body name="thigh" pos="0 0 1">
      <joint name="hip" type="hinge" axis="0 1 0"/>
      <geom type="capsule" size="0.04" fromto="0 0 0 0 0 -0.3" density="800"/>
      <body name="shin" pos="0 0 -0.3">
        <joint name="knee" type="hinge" axis="0 1 0"/>
        <geom name="bone" type="cylinder" size="0.03" fromto="0 0 0 0 0 -{L}" density="1000"/>
        <geom name="plate" type="box" size="0.05 0.02 {T}" pos="0 0 -{H}" density="1000"/>
        <site name="skin" type="capsule" size="0.035" fromto="0 0 0 0 0 -{L}"/>
        <body name="toe" pos="0 0 -{L}">
          <joint name="ankle" type="hinge" axis="0 1 0"/>
          <geom type="sphere" size="0.03" density="500"/>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>"""


def _shin(length: float) -> mujoco.MjModel:
    """The shin at ``length``, its plate across the axis as thick as the shrink leaves it."""
    numbers = {"L": length, "H": length / 2, "T": 0.01 * length / 0.4}
    return mujoco.MjModel.from_xml_string(SHIN.format(**{k: repr(v) for k, v in numbers.items()}))


def _tensor(model: mujoco.MjModel, body: int) -> np.ndarray:
    rot = np.empty(9)
    mujoco.mju_quat2Mat(rot, model.body_iquat[body])
    rot = rot.reshape(3, 3)
    return rot @ np.diag(model.body_inertia[body]) @ rot.T


def test_a_shortened_segment_is_the_segment_compiled_shorter():
    """Known answer: a shin of uniform parts (a cylinder, a plate across it, the plate's
    thickness shrunk with the rest) at 0.6 of its length is the shin MuJoCo compiles from
    the shorter file: geometry, mass, centre of
    mass and inertia; its child moves up with its end."""
    base, short = _shin(0.4), _shin(0.24)
    model = changed_model(base, (Field("body_length", "shin"),), np.array([0.6]))
    shin, toe = base.body("shin").id, base.body("toe").id
    assert model.body_mass[shin] == pytest.approx(short.body_mass[shin], rel=1e-12)
    np.testing.assert_allclose(model.body_ipos[shin], short.body_ipos[shin], atol=1e-14)
    np.testing.assert_allclose(_tensor(model, shin), _tensor(short, shin), rtol=0, atol=1e-14)
    for name in ("geom_pos", "geom_size", "geom_rbound", "geom_aabb", "site_pos", "site_size"):
        np.testing.assert_allclose(getattr(model, name), getattr(short, name), atol=1e-14)
    np.testing.assert_allclose(model.body_pos[toe], short.body_pos[toe], atol=1e-14)
    thigh = base.body("thigh").id  # the parent and the child's own mass are untouched
    for b in (thigh, toe):
        assert model.body_mass[b] == base.body_mass[b]


def test_a_factor_of_one_changes_no_value_of_the_model():
    base = _shin(0.4)
    model = changed_model(base, (Field("body_length", "shin"),), np.array([1.0]))
    for name in dir(base):
        a = getattr(base, name, None)
        if isinstance(a, np.ndarray) and a.dtype != object:
            assert np.array_equal(a, getattr(model, name), equal_nan=True), name


@pytest.fixture(scope="module")
def robots():
    go1 = from_dict({"run": {"threads": 1}, "robot": {"mjcf": str(GO1)}})
    return {"lower_back": robot_for(Config()), "FR_calf": robot_for(go1)}


@needs_c
@pytest.mark.parametrize("body", ["lower_back", "FR_calf"])
def test_both_engines_shorten_a_leg_alike_and_a_factor_of_one_is_the_robot(robots, body):
    """The quadruped's lower leg (one capsule) and the Go1's calf (a capsule, a foot sphere
    and a touch site, in a bounding-volume tree), a body_mass field beside it. The compiled
    engine reuses a thread's model between simulations: the row after a shortened one must
    be the whole robot again."""
    robot = robots[body]
    rng = np.random.default_rng(1)
    fields = (Field("body_mass", body), Field("body_length", body))
    m0 = float(robot.model.body(body).mass[0])
    values = np.array([[m0, 1.0], [m0 + 0.3, 0.5], [m0, 0.7], [m0, 1.0]])
    sims = SimParams(values, np.zeros((4, robot.wiring.n_sensors), int), fields)
    controllers = rng.uniform(-1, 1, (4, robot.shape.weights))
    controllers[3] = controllers[0]
    a = make_engine("c", 1).rollout(robot, sims, controllers, 150)
    b = NumpyEngine(1).rollout(robot, sims, controllers, 150)
    np.testing.assert_allclose(a.com, b.com, atol=1e-9, rtol=0)
    np.testing.assert_allclose(a.sensors, b.sensors, atol=1e-9, rtol=0)
    np.testing.assert_array_equal(a.fell, b.fell)
    plain = SimParams(np.zeros((1, 0)), np.zeros((1, robot.wiring.n_sensors), int), ())
    whole = make_engine("c", 1).rollout(robot, plain, controllers[:1], 150)
    np.testing.assert_array_equal(a.com[0], whole.com[0])  # factor 1: the robot, to the bit
    np.testing.assert_array_equal(a.com[3], whole.com[0])  # after a shortened simulation
    assert np.abs(a.com[1] - a.com[0]).max() > 0.01  # and a shortened leg walks otherwise


def test_a_shortened_back_leg_tilts_the_standing_robot_backwards(robots):
    """Physics: with the back lower leg at half its length, the robot standing under zero
    commands pitches nose-up and its back comes down; its front leg's foot still bears
    weight."""
    robot = robots["lower_back"]

    def stand(length: float) -> tuple[float, float]:
        model = changed_model(robot.model, (Field("body_length", "lower_back"),), [length])
        data = mujoco.MjData(model)
        mujoco.mj_resetDataKeyframe(model, data, robot.stand_key)
        mujoco.mj_step(model, data, nstep=300)
        torso = model.body("torso").id
        return float(data.xmat[torso][6]), float(data.xpos[torso][2])  # x axis's z; height

    (tilt, height), (tilt0, height0) = stand(0.5), stand(1.0)
    assert abs(tilt0) < 0.01 and tilt > 0.1  # its front (+x) up: the x axis points upwards
    assert height < height0


def test_an_undeclared_leg_shortened_mid_run_is_named_from_two_trials_after_it():
    event = {"kind": "body_length", "body": "lower_back", "value": 0.525}
    problem, truth, before, after = damaged_trials(event)
    assert [p.name for p in library(problem) if p.kind == "body_length"] == [
        "lower_front",
        "lower_back",
        "lower_left",
        "lower_right",
    ]
    found = diagnose(problem, make_engine("auto", 1), truth, before, after)
    assert (found.kind, found.name) == ("body_length", "lower_back")
    assert abs(found.value - 0.525) < 0.01 and found.fitness > 0.999 > found.unchanged


@needs_c
def test_export_writes_a_shortened_leg_and_retraces_the_engine(robots):
    robot = robots["FR_calf"]
    fields = (Field("body_mass", "FR_calf"), Field("body_length", "FR_calf"))
    sim = SimParams(np.array([[0.25, 0.6]]), np.zeros((1, robot.wiring.n_sensors), int), fields)
    controller = np.random.default_rng(2).uniform(-1, 1, (1, robot.shape.weights))
    expected = make_engine("c", 1).rollout(robot, sim, controller, 80)
    model = mujoco.MjModel.from_xml_string(estimated_mjcf(robot, sim, "test"))
    written = sim.model(robot)
    calf = robot.model.body("FR_calf").id
    assert model.body_mass[calf] == written.body_mass[calf]
    np.testing.assert_allclose(_tensor(model, calf), _tensor(written, calf), atol=1e-15)
    for name in ("body_ipos", "body_pos", "geom_pos", "geom_size", "geom_rbound", "site_pos"):
        np.testing.assert_allclose(getattr(model, name), getattr(written, name), atol=1e-15)
    com = run_controller(model, controller[0], sim.lags[0], 80, robot.spec.substeps)
    np.testing.assert_allclose(com, expected.com[0], atol=1e-9, rtol=0)


def test_what_cannot_be_shortened_is_refused():
    """(A configuration's refusals: tests/test_any_robot.py.)"""
    oblique = SHIN.format(L="0.4", H="0.2", T="0.01").replace(
        'pos="0 0 -0.2"', 'pos="0 0 -0.2" euler="0 30 0"'
    )
    with pytest.raises(ValueError, match="oblique"):
        length_writes(mujoco.MjModel.from_xml_string(oblique), 2)
    with pytest.raises(ConfigError, match="value must be a number in \\[0.05, 1\\]"):
        event = {"after_trial": 2, "kind": "body_length", "body": "lower_back", "value": 1.2}
        parse_target({"target": {"events": [event]}}, "t")


def test_export_of_a_robot_whose_inertia_comes_from_its_geoms_writes_its_mass():
    """The Ant's compiler says inertiafromgeom="true", which ignores an <inertial>: the
    exported mass must still be the estimate (it was the default until 0.26.0)."""
    ant = Path(__file__).parents[1] / "examples" / "robots" / "ant" / "ant.xml"
    robot = robot_for(from_dict({"robot": {"mjcf": str(ant)}}))
    fields = (Field("body_mass", "torso"),)
    sim = SimParams(np.array([[9.0]]), np.zeros((1, robot.wiring.n_sensors), int), fields)
    model = mujoco.MjModel.from_xml_string(estimated_mjcf(robot, sim, "test"))
    torso = robot.model.body("torso").id
    assert model.body_mass[torso] == 9.0 != robot.model.body_mass[torso]
    others = np.arange(model.nbody) != torso
    np.testing.assert_array_equal(model.body_mass[others], robot.model.body_mass[others])


def test_an_icy_floor_is_told_apart_from_damage_to_the_body():
    """The floor's friction falls to 0.2 after trial 2 (every contact's: MuJoCo takes the
    larger of two geoms' coefficients), between the coarse sweep's values: named as the
    environment's change, its value refined to within 0.05 (the range is 1.4 wide)."""
    event = {"kind": "geom_friction", "geom": "*", "value": 0.2}
    problem, truth, before, after = damaged_trials(event, steps=300)
    found = diagnose(problem, make_engine("auto", 1), truth, before, after)
    assert (found.kind, found.name) == ("geom_friction", "*") and found.environment
    assert abs(found.value - 0.2) < 0.05 and found.fitness > found.unchanged
    assert found.said().startswith("the floor changed: geom_friction * ")
