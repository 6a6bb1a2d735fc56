"""The quadruped's video: a run replayed in its model from a 3/4 view (``walk --robot quadruped
--video``, ``recover --robot quadruped --video``).

Every frame poses the model run (:attr:`~aquawalk.quadruped.walk.QuadrupedRun.model`, the built-in
quadruped or the user's watered MJCF) at the ``qpos`` the log recorded, a camera looking down on
the trunk from its front left (:data:`CAMERA_AZIMUTH_DEG`, :data:`CAMERA_ELEVATION_DEG`)
and following it; the overlay (:func:`aquawalk.experiments.video.overlay`, the biped's) gives the
time, the current's speed and heading with an arrow drawn in the frame's projection of its
direction, the swings begun, a banner while a push lasts (the current off its steady part by
more than :data:`PUSH_MARK_MPS`) and after a fall. Rendered offscreen in a child process with
``MUJOCO_GL`` (default ``egl``), as the biped's; the model handed over as MuJoCo's binary file.
"""

from __future__ import annotations

import math
import sys
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from ..experiments.video import (
    BANNER_FALL,
    BANNER_PUSH,
    FALL_HOLD_S,
    HEIGHT,
    WIDTH,
    VideoError,
    overlay,
    render_in_child,
)
from ..files import atomic_path
from .design import LEGS
from .walk import QuadrupedRun

#: the camera: in front of the walk (+x) and to its left (+y), looking down, degrees; its distance, m
CAMERA_AZIMUTH_DEG = 225.0
CAMERA_ELEVATION_DEG = -25.0
CAMERA_DISTANCE_M = 1.6
#: the camera follows the trunk smoothed over this window (s): the gait's sway does not shake it
FOLLOW_WINDOW_S = 1.0
#: the current off its steady part by more than this is a push (m/s)
PUSH_MARK_MPS = 0.01


def screen_direction(
    flow_xy: tuple[float, float], azimuth_deg: float, elevation_deg: float
) -> tuple[float, float]:
    """Where a horizontal world direction ``flow_xy`` points on the frame of a MuJoCo free camera
    at ``azimuth_deg``, ``elevation_deg``: a unit (right, up) vector ((0, 0) for no flow)."""
    a, e = math.radians(azimuth_deg), math.radians(elevation_deg)
    forward = np.array([math.cos(a) * math.cos(e), math.sin(a) * math.cos(e), math.sin(e)])
    right = np.array([math.sin(a), -math.cos(a), 0.0])
    up = np.cross(right, forward)
    v = np.array([flow_xy[0], flow_xy[1], 0.0])
    s = np.array([float(v @ right), float(v @ up)])
    n = float(np.linalg.norm(s))
    return (0.0, 0.0) if n < 1e-12 else (float(s[0] / n), float(s[1] / n))


def swings_begun(log: dict[str, np.ndarray]) -> np.ndarray:
    """The number of swings begun by each row of the log: a leg's stance flag falling to 0."""
    total = np.zeros(log["t"].size)
    for k in LEGS:
        stance = log[f"{k}_stance"] > 0.5
        lifts = np.concatenate([[False], stance[:-1] & ~stance[1:]])
        total += np.cumsum(lifts)
    return total


def render_quadruped_video(
    run: QuadrupedRun,
    path: str | Path,
    *,
    fps: int = 30,
    speed: float = 1.0,
    fall: tuple[str, float] | None = None,
) -> Path:
    """Replay ``run`` from the 3/4 view and write an MP4 at ``fps`` (see the module); ``fall``: the
    run's ``(fall_reason, time in s)``, its last frame then held :data:`FALL_HOLD_S` labelled;
    ``speed`` > 1 plays faster than real time. Raises :class:`VideoError` with the reason when
    offscreen rendering is not available."""
    import mujoco

    if run.model is None or run.qpos is None:
        raise VideoError("no video: the run holds no model and poses to replay")
    out = Path(path)
    log = run.log
    steady = np.asarray(run.params.current.velocity[:2], dtype=float)
    shown = np.column_stack(
        [log["t"], log["current_x"], log["current_y"], swings_begun(log), log["x"], log["y"], log["z"]]
    )
    with tempfile.TemporaryDirectory(prefix="aquawalk-video-") as tmp:
        model_file = Path(tmp) / "model.mjb"
        mujoco.mj_saveModel(run.model, str(model_file), None)
        replay = Path(tmp) / "replay.npy"
        np.save(replay, np.column_stack([shown, run.qpos]))
        args = [str(model_file), str(replay), str(out), str(fps), str(speed)]
        args += [repr(float(steady[0])), repr(float(steady[1]))]
        return render_in_child(__name__, args, out, fall)


def _banner(
    t_s: float, flow: np.ndarray, steady: np.ndarray, fall: tuple[str, float] | None
) -> tuple[str, Any] | None:
    if fall is not None and t_s >= fall[1] - 1e-9:
        return f"FELL at t = {fall[1]:.2f} s: {fall[0]}", BANNER_FALL
    if float(np.linalg.norm(flow - steady)) > PUSH_MARK_MPS:
        return f"PUSH: current {float(np.linalg.norm(flow)):.3f} m/s", BANNER_PUSH
    return None


def _smoothed_track(t: np.ndarray, xyz: np.ndarray) -> np.ndarray:
    from ..experiments.smoothing import smoothed

    if t.size < 2:
        return xyz.copy()
    w = max(1, round(FOLLOW_WINDOW_S / float(np.median(np.diff(t)))))
    return np.column_stack([smoothed(xyz[:, a], w) for a in range(3)])


def _render(
    model_file: Path,
    q: np.ndarray,
    path: Path,
    fps: int,
    speed: float,
    steady: np.ndarray,
    fall: tuple[str, float] | None,
) -> Path:
    import imageio.v2 as imageio
    import mujoco

    model = mujoco.MjModel.from_binary_path(str(model_file))
    model.vis.global_.offwidth = max(model.vis.global_.offwidth, WIDTH)
    model.vis.global_.offheight = max(model.vis.global_.offheight, HEIGHT)
    data = mujoco.MjData(model)
    renderer = mujoco.Renderer(model, HEIGHT, WIDTH)
    t, flow, steps, track, poses = q[:, 0], q[:, 1:3], q[:, 3], q[:, 4:7], q[:, 7:]
    follow = _smoothed_track(t, track)
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.distance, cam.elevation, cam.azimuth = CAMERA_DISTANCE_M, CAMERA_ELEVATION_DEG, CAMERA_AZIMUTH_DEG
    frames = np.arange(t[0], t[-1], speed / fps) if t.size > 1 else t[:1]
    if fall is not None:
        frames = np.concatenate([frames, np.full(max(1, round(FALL_HOLD_S * fps)), t[-1])])
    try:
        with atomic_path(path) as tmp:
            writer: Any = imageio.get_writer(tmp, fps=fps, codec="libx264", quality=7, macro_block_size=8)
            with writer:
                for tf in frames:
                    k = min(int(np.searchsorted(t, tf)), t.size - 1)
                    data.qpos[:] = poses[k]
                    mujoco.mj_forward(model, data)
                    cam.lookat[:] = (follow[k, 0], follow[k, 1], 0.6 * follow[k, 2])
                    renderer.update_scene(data, camera=cam)
                    v = flow[k]
                    size = float(np.linalg.norm(v))
                    heading = math.degrees(math.atan2(v[1], v[0])) % 360.0 if size > 0 else 0.0
                    text = [
                        "quadruped, free on the floor: it can fall",
                        f"t = {t[k]:5.2f} s" + (f"  (x{speed:g})" if speed != 1 else ""),
                        f"current {size:.3f} m/s toward {heading:.0f} deg",
                        f"swings: {int(steps[k])}",
                    ]
                    direction = screen_direction((float(v[0]), float(v[1])), cam.azimuth, cam.elevation)
                    frame = overlay(
                        renderer.render(), text, size, _banner(float(t[k]), v, steady, fall), direction
                    )
                    writer.append_data(frame)
    finally:
        renderer.close()
    return path


def main(argv: list[str]) -> int:
    """``python -m aquawalk.quadruped.video MODEL.mjb REPLAY.npy OUT.mp4 FPS SPEED VX VY [REASON T]``
    (``VX VY``: the steady current, m/s; ``REASON T``: the run's fall and its time, s)."""
    model_file, replay, out, fps, speed, vx, vy = argv[:7]
    fall = (argv[7], float(argv[8])) if len(argv) >= 9 else None
    q = np.load(replay)
    _render(Path(model_file), q, Path(out), int(fps), float(speed), np.array([float(vx), float(vy)]), fall)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
