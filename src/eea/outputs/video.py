"""``eea video RUN_DIR``: an MP4 of a pass's controller in its simulator (and on the target).

The controller of pass N runs in the simulator it was evolved in (the estimate after pass
N - 1) and, with ``--side-by-side`` and a simulated target, on the target beside it; both
stepped by `eea.outputs.export.run_controller`, so the picture is the run's own simulation. A
tracking camera follows the torso, and each frame carries the pass, the distance walked so
far and the time. Frames are rendered off-screen by MuJoCo's renderer in a child process
(``python -m eea.outputs.video``) under ``MUJOCO_GL=egl``, then ``osmesa`` if EGL fails, and
encoded as H.264 by imageio's ffmpeg plugin (``pip install 'eea[video]'``).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

from eea.errors import EeaError

FPS = 25
"""Frames per second of the video (real time: 1 s of video is 1 s of simulation)."""
SIZE = (320, 240)
"""Width and height of one view (pixels; H.264 wants multiples of 16)."""
GL_BACKENDS = ("egl", "osmesa")


def _annotate(image: np.ndarray, lines: list[str]) -> np.ndarray:
    from PIL import Image, ImageDraw

    picture = Image.fromarray(image)
    draw = ImageDraw.Draw(picture)
    for k, line in enumerate(lines):
        draw.text((6, 4 + 12 * k), line, fill=(255, 255, 255))
    return np.asarray(picture)


def _with_checker_floor(mjcf: str) -> str:
    """The same model with a checkered floor (appearance only), so motion is visible."""
    import xml.etree.ElementTree as ET

    root = ET.fromstring(mjcf)
    asset = root.find("asset")
    if asset is None:
        asset = ET.Element("asset")
        root.insert(0, asset)
    ET.SubElement(
        asset,
        "texture",
        name="eea_floor",
        type="2d",
        builtin="checker",
        rgb1="0.35 0.4 0.45",
        rgb2="0.25 0.28 0.32",
        width="256",
        height="256",
    )
    ET.SubElement(asset, "material", name="eea_floor", texture="eea_floor", texrepeat="40 40")
    for geom in root.iter("geom"):
        if geom.get("name") == "floor":
            geom.set("material", "eea_floor")
    return ET.tostring(root, encoding="unicode")


def _frames(
    mjcf: str, genome: np.ndarray, steps: int, title: str, pass_index: int
) -> list[np.ndarray]:
    """Render one rollout: a frame every 1 / FPS s of simulated time, annotated."""
    import mujoco

    from eea.outputs.export import lags_of, run_controller

    model = mujoco.MjModel.from_xml_string(_with_checker_floor(mjcf))
    lags, substeps = lags_of(model)
    dt = model.opt.timestep * substeps
    stride = max(1, round(1.0 / (FPS * dt)))
    from eea.outputs.export import _text

    root = model.body(_text(model, "eea_root", "torso")).id
    forward = _text(model, "eea_forward", "x")
    axis, sign = "xyz".index(forward[-1]), -1.0 if forward.startswith("-") else 1.0
    camera = mujoco.MjvCamera()
    camera.type = mujoco.mjtCamera.mjCAMERA_TRACKING
    camera.trackbodyid = root
    camera.distance, camera.elevation, camera.azimuth = 2.4, -20.0, 120.0
    frames: list[np.ndarray] = []
    start: list[float] = []
    shown = mujoco.MjvOption()
    if not (model.geom_contype == 0).any():  # no visual geoms (left out): show the colliding
        shown.geomgroup[:] = 1
    with mujoco.Renderer(model, SIZE[1], SIZE[0]) as renderer:

        def on_step(t: int, data: mujoco.MjData) -> None:
            if not start:
                start.append(float(data.subtree_com[root][axis]))
            if t % stride:
                return
            renderer.update_scene(data, camera, scene_option=shown)
            walked = sign * (float(data.subtree_com[root][axis]) - start[0])
            text = [title, f"pass {pass_index}  t = {t * dt:5.2f} s", f"distance {walked:6.2f} m"]
            frames.append(_annotate(renderer.render(), text))

        run_controller(model, genome, lags, steps, substeps, on_step)
    return frames


def render(job: dict) -> int:
    """Child process: render the views a job names and write the MP4; return frames."""
    import imageio.v2 as imageio

    views = [
        _frames(v["mjcf"], np.array(v["genome"]), job["steps"], v["title"], job["pass"])
        for v in job["views"]
    ]
    n = min(len(v) for v in views)
    with imageio.get_writer(job["out"], fps=FPS, codec="libx264", macro_block_size=16) as w:
        for k in range(n):
            w.append_data(np.concatenate([v[k] for v in views], axis=1))
    return n


def make_video(out: Path, pass_index: int | None, path: Path, side_by_side: bool) -> int:
    """Render pass ``pass_index`` of the run in ``out`` into ``path``; return the frames.

    Raises:
        RunDirError: for a pass the run does not have.
        EeaError: where no off-screen OpenGL works or the video plugin is missing.
    """
    from eea.outputs.export import estimated_mjcf
    from eea.runs.pinned import run_problem
    from eea.runs.runner import read_run
    from eea.runs.store import finished_pass, load_pass
    from eea.runs.targets import read_truth
    from eea.runs.writer import pass_simulator

    try:
        import imageio_ffmpeg  # noqa: F401
    except ImportError:
        raise EeaError(
            "eea video needs imageio and imageio-ffmpeg: pip install 'eea[video]'"
        ) from None
    config, meta, _ = read_run(out)
    p = finished_pass(out, pass_index)
    arrays = load_pass(out, p)
    problem = run_problem(out, config, meta)
    robot = problem.robot
    views = [
        {
            "mjcf": estimated_mjcf(robot, pass_simulator(arrays, problem.space), "eea video"),
            "genome": arrays["controller"].tolist(),
            "title": "simulator",
        }
    ]
    if side_by_side:
        truth = read_truth(out)
        if truth is None:
            raise EeaError(
                "--side-by-side needs a simulated target (truth.toml); this run has none"
            )
        views.append(
            {
                "mjcf": estimated_mjcf(robot, truth.simulator(robot), "eea video"),
                "genome": arrays["controller"].tolist(),
                "title": "target",
            }
        )
    job = {"views": views, "steps": config.exploration.steps, "pass": p, "out": str(path)}
    errors = []
    for backend in GL_BACKENDS:
        env = {**os.environ, "MUJOCO_GL": backend, "PYOPENGL_PLATFORM": backend}
        done_ = subprocess.run(
            [sys.executable, "-m", "eea.outputs.video"],
            input=json.dumps(job),
            capture_output=True,
            text=True,
            env=env,
            check=False,
        )
        if done_.returncode == 0:
            return int(done_.stdout.strip() or 0)
        last = (done_.stderr.strip().splitlines() or ["no output"])[-1]
        errors.append(f"{backend}: {last}")
    raise EeaError(
        "off-screen rendering failed with every backend ("
        + "; ".join(errors)
        + "): install EGL (libegl1) or OSMesa (libosmesa6)"
    )


if __name__ == "__main__":  # the rendering child of make_video
    print(render(json.loads(sys.stdin.read())))
