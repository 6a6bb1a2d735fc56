"""The quadruped's video from a 3/4 view (aquawalk.quadruped.video): the current's arrow drawn
in the frame's projection, frames of the run offscreen, a push marked while it lasts."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from aquawalk.experiments.video import BANNER_PUSH, HEIGHT, WIDTH, VideoError
from aquawalk.params import Params
from aquawalk.quadruped.recover import run_quadruped_recover
from aquawalk.quadruped.video import CAMERA_AZIMUTH_DEG, render_quadruped_video, screen_direction
from aquawalk.quadruped.walk import run_quadruped_walk

QUAD = Params().with_overrides(robot={"model": "quadruped"})


def test_the_flow_arrow_is_the_flow_seen_by_the_camera() -> None:
    # from the front left (azimuth 225 deg), the robot faces the camera: its left (+y) goes to the
    # frame's right and its front (+x) to the frame's left, both toward the viewer (down the frame,
    # foreshortened by the 25 deg the camera looks down)
    right, up = screen_direction((0.0, 1.0), CAMERA_AZIMUTH_DEG, -25.0)
    half = np.sqrt(0.5)
    assert right == pytest.approx(half / np.hypot(half, half * np.sin(np.radians(25.0))))
    assert up < 0.0
    right, up = screen_direction((1.0, 0.0), CAMERA_AZIMUTH_DEG, -25.0)
    assert right < 0.0 and up < 0.0
    # level, a flow along the line of sight is a point; looking down, it runs up the frame
    assert screen_direction((-1.0, -1.0), 225.0, 0.0) == (0.0, 0.0)
    assert screen_direction((-1.0, -1.0), 225.0, -25.0) == pytest.approx((0.0, 1.0), abs=1e-12)
    assert screen_direction((0.0, 0.0), 225.0, -25.0) == (0.0, 0.0)


def _frames(path: Path) -> list[np.ndarray]:
    import imageio.v2 as imageio

    return list(iter(imageio.get_reader(path, format="FFMPEG")))


def _banner_is_push_blue(frame: np.ndarray) -> bool:
    pixel = frame[HEIGHT - 30, WIDTH // 2].astype(float)
    return bool(np.linalg.norm(pixel - np.array(BANNER_PUSH[:3])) < 60.0)


@pytest.mark.slow
def test_a_push_is_rendered_and_marked_while_it_lasts(tmp_path: Path) -> None:
    run, _ = run_quadruped_recover(QUAD, 1.0, push_heading_deg=90.0)
    try:
        out = render_quadruped_video(run, tmp_path / "recover.mp4", fps=10)
    except VideoError as err:  # a machine without an OpenGL back-end: the error must say so
        assert "MUJOCO_GL" in str(err) and "OSMesa" in str(err)
        return
    frames = _frames(out)
    assert 10 <= len(frames) <= 11  # 1 s at 10 frames per second (the container may add one)
    assert frames[0].shape == (HEIGHT, WIDTH, 3)
    assert frames[5].std() > 5.0  # a picture, not a blank frame
    # the paper's first push starts at 0 s: marked from the frames after its onset
    assert _banner_is_push_blue(frames[5])
    # a walk in still water has no push to mark
    still = run_quadruped_walk(QUAD, 0.6)
    quiet = _frames(render_quadruped_video(still, tmp_path / "walk.mp4", fps=10))
    assert not any(_banner_is_push_blue(f) for f in quiet)


@pytest.mark.slow
def test_cli_video_of_a_quadruped_walk(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    import json

    from aquawalk.cli.main import main

    out = tmp_path / "w"
    code = main(["walk", "--robot", "quadruped", "--duration", "0.5", "--video", "--out", str(out)])
    summary = json.loads((out / "summary.json").read_text())  # kept, a video or not
    if code != 0:  # a machine without an OpenGL back-end: one line saying so
        assert "MUJOCO_GL" in capsys.readouterr().err and "video" not in summary
        return
    assert summary["video"].endswith("walk.mp4")
    assert len(_frames(out / "walk.mp4")) >= 15  # 0.5 s at 30 frames per second
