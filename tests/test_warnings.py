"""MuJoCo's warnings never reach stdout, whatever the engine, and import eea changes nothing."""

from __future__ import annotations

import subprocess
import sys
import textwrap

SCRIPT = textwrap.dedent(
    """
    import mujoco, numpy as np
    import eea, eea.rollout
    from eea.rollout import c_engine
    assert mujoco.get_mju_user_warning() is None, "import eea installed a warning handler"
    if {hide}:
        c_engine._load = lambda: (None, "hidden for the test")
    from eea.robot.spec import RobotSpec
    from eea.robot.build import build_robot
    from eea.rollout.numpy_engine import NumpyEngine
    from eea.robot.simparams import SimParams
    engine = NumpyEngine(2)
    robot = build_robot(RobotSpec(kp=2000.0, max_torque=60.0, fall_height=0.0, max_tilt=180.0))
    rng = np.random.default_rng(0)
    r = engine.rollout(robot, SimParams.default(robot, 20), rng.uniform(-1, 1, (20, 68)), 100)
    print("unstable", int(r.unstable.sum()))
    """
)


def run(tmp_path, hide: bool) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-c", SCRIPT.format(hide=hide)],
        capture_output=True,
        text=True,
        cwd=tmp_path,
    )


def test_numpy_engine_without_the_compiled_library_stays_quiet(tmp_path):
    done = run(tmp_path, hide=True)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "unstable 6"  # flagged, and nothing else printed
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()


def test_numpy_engine_with_the_compiled_library_stays_quiet(tmp_path):
    done = run(tmp_path, hide=False)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "unstable 6"
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()
