"""eea video: the expected frames at the expected size, and the report's links."""

from __future__ import annotations

import pytest

from eea.cli import main
from eea.errors import EeaError
from tests.helpers import tiny_run

TINY = (
    "[run]\npasses = 2\nseed = 2\nthreads = 1\n[exploration]\npopulation = 8\n"
    "generations = 2\nsteps = 40\n[estimation]\npopulation = 8\ngenerations = 2\n"
)


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    return tiny_run(tmp_path_factory.mktemp("video"), TINY)


def _render(run, path, side):
    from eea.outputs.video import make_video

    try:
        return make_video(run, 2, path, side)
    except EeaError as err:
        if "off-screen rendering failed" in str(err):
            pytest.skip(f"no off-screen OpenGL here: {err}")
        raise


@pytest.mark.slow
@pytest.mark.parametrize("side", [False, True])
def test_video_has_the_expected_frames_and_size(run, tmp_path, side):
    import imageio.v2 as imageio

    from eea.outputs.video import FPS, SIZE

    path = tmp_path / "v.mp4"
    frames = _render(run, path, side)
    expected = round(40 * 0.01 * FPS)  # 40 steps of 0.01 s at 25 frames per second
    assert frames == expected
    reader = imageio.get_reader(str(path))
    assert reader.count_frames() == expected
    width, height = reader.get_meta_data()["size"]
    assert (width, height) == (SIZE[0] * (2 if side else 1), SIZE[1])
    first, last = reader.get_data(0), reader.get_data(expected - 1)
    assert first.std() > 5  # a picture, not a blank frame
    assert abs(first.astype(float) - last).mean() > 0.5  # the robot (or camera) moved


def test_video_refuses_bad_input_in_one_line(run, tmp_path, capsys):
    (tmp_path / "plain").mkdir()
    assert main(["video", str(tmp_path / "plain")]) == 2
    assert "not a run directory" in capsys.readouterr().err
    assert main(["video", str(run), "--pass", "3"]) == 2
    assert "--pass must be in [1, 2]" in capsys.readouterr().err
    assert main(["video", str(run), "--out", str(tmp_path / "no" / "v.mp4")]) == 2
    assert "does not exist" in capsys.readouterr().err


@pytest.mark.slow
def test_report_renders_and_links_the_first_and_last_pass(run, capsys):
    assert main(["report", str(run), "--no-sensitivity"]) == 0
    text = (run / "report.md").read_text()
    assert "## Videos" in text
    if "Not rendered" in text:
        pytest.skip(text.split("Not rendered: ")[1].splitlines()[0])
    for p in (1, 2):
        assert f"videos/run_pass_{p:03d}.mp4" in text
        assert (run / "videos" / f"run_pass_{p:03d}.mp4").stat().st_size > 1000
    stamp = (run / "videos" / "run_pass_001.mp4").stat().st_mtime_ns
    assert main(["report", str(run), "--no-sensitivity"]) == 0  # rendered once, then linked
    assert (run / "videos" / "run_pass_001.mp4").stat().st_mtime_ns == stamp
    assert main(["report", str(run), "--no-sensitivity", "--no-video"]) == 0
    assert "## Videos" not in (run / "report.md").read_text()
