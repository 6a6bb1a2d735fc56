"""Offscreen MP4 of a run, rendered by MuJoCo (EGL or OSMesa through Mesa) from its log.

MuJoCo picks its OpenGL back-end (``MUJOCO_GL``) when it is first imported, and a back-end
that cannot load breaks the import itself. The video is therefore rendered in a child process
(``python -m aquawalk.experiments.video``) with ``MUJOCO_GL=egl`` unless the caller chose
another: the run that made the log never depends on OpenGL, and a machine without it gets a
clear :class:`VideoError` instead of a crash.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import AquawalkError
from ..files import atomic_path, record_output
from ..params import Params, load_params
from .runner import LOG_COLUMNS, RunLog

#: the log columns the replay needs on the boom mount: trunk position and joint positions (qpos
#: order); the free mount's also has the pitch and the ankles (:func:`replay_columns`)
REPLAY_COLUMNS: tuple[str, ...] = ("t", "x", "z", "Q1", "L1", "Q2", "L2")


def replay_columns(params: Params) -> tuple[str, ...]:
    """``t`` and the twin's joint positions in its qpos order (the log names them the same)."""
    from ..sim.model import joint_names

    return ("t", *joint_names(params))


#: columns of the overlay drawn on each frame: time, flow velocity along x (world), step count
OVERLAY_COLUMNS: tuple[str, ...] = ("current_x", "step")

#: frame size, pixels
WIDTH, HEIGHT = 960, 544  # multiples of 16, the encoder's macro block: no rescaling
#: vertical field of view of the camera, degrees (MuJoCo's default)
FOVY_DEG = 45.0
#: height the camera frames, m: the robot (about 0.9 m) with a margin
FRAMED_HEIGHT_M = 1.4


class VideoError(AquawalkError):
    """Rendering is not available here (no OpenGL back-end, no ffmpeg)."""


#: a foot off the floor for less than this is a bounce at touch-down, not a step, s
MIN_SWING_S = 0.2


def swings(log: RunLog) -> list[tuple[int, int, int | None]]:
    """The steps of a run, ``(foot, lift-off row, touch-down row or None)`` in the order of their
    lift-off: a lift-off (``foot_k_stance`` from 1 to 0) after which the foot stays off the floor
    for at least :data:`MIN_SWING_S`, and the foot's next touch-down (0 to 1)."""
    t = log["t"]
    out: list[tuple[int, int, int | None]] = []
    for k in (1, 2):
        stance = np.nan_to_num(log[f"foot_{k}_stance"]) > 0.5
        lifts = np.flatnonzero(stance[:-1] & ~stance[1:]) + 1
        lands = np.flatnonzero(~stance[:-1] & stance[1:]) + 1
        for i in lifts:
            later = lands[lands > i]
            if later.size == 0 or t[later[0]] - t[i] >= MIN_SWING_S:
                out.append((k, int(i), int(later[0]) if later.size else None))
    return sorted(out, key=lambda s: (s[1], s[0]))


def step_count(log: RunLog) -> np.ndarray[Any, np.dtype[np.float64]]:
    """Swings begun up to each row (the lift-offs of :func:`swings`)."""
    n = np.zeros(log["t"].size)
    for _foot, i, _land in swings(log):
        n[i:] += 1
    return n


def framing(x: np.ndarray[Any, Any]) -> tuple[float, float]:
    """Centre (m) and camera distance (m) of a fixed side view that holds every trunk position of
    ``x`` with the whole robot, at :data:`FOVY_DEG` and the frame's aspect ratio."""
    lo, hi = float(np.nanmin(x)), float(np.nanmax(x))
    width = (hi - lo) + 1.0  # the robot's length, the legs' reach and a margin
    half = np.tan(np.radians(FOVY_DEG / 2))
    distance = max(FRAMED_HEIGHT_M / 2 / half, width / 2 / (half * WIDTH / HEIGHT))
    return 0.5 * (lo + hi), float(distance)


def render_video(params: Params, log: RunLog, path: str | Path, *, fps: int = 30, speed: float = 1.0) -> Path:
    """Replay ``log`` (trunk and joint positions) in the twin and write an MP4 at ``fps``.

    A fixed side camera frames the whole run; the overlay gives the time, the current's velocity and
    the swings begun. ``speed`` > 1 plays faster than real time. Rendered offscreen in a child
    process with ``MUJOCO_GL`` (default ``egl``); raises :class:`VideoError` with the reason when it cannot.
    """
    out = Path(path)
    with tempfile.TemporaryDirectory(prefix="aquawalk-video-") as tmp:
        params_file = Path(tmp) / "params.toml"
        params_file.write_text(params.to_toml(), encoding="utf-8")
        replay = Path(tmp) / "replay.npy"
        overlay = np.column_stack([log["current_x"], step_count(log)])
        np.save(replay, np.column_stack([*(log[c] for c in replay_columns(params)), overlay]))
        env = dict(os.environ)
        env.setdefault("MUJOCO_GL", "egl")
        cmd = [sys.executable, "-m", __name__, str(params_file), str(replay), str(out), str(fps), str(speed)]
        proc = subprocess.run(cmd, env=env, capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        lines = [ln for ln in proc.stderr.strip().splitlines() if ln.strip()]
        reason = lines[-1] if lines else f"exit code {proc.returncode}"
        raise VideoError(
            f"no video (MUJOCO_GL={env['MUJOCO_GL']}): {reason}; offscreen rendering needs Mesa's EGL "
            "(MUJOCO_GL=egl, Debian libegl1) or OSMesa (MUJOCO_GL=osmesa, libosmesa6), and imageio-ffmpeg"
        )
    record_output(out)  # written by the child: listed in the output folder's manifest here
    return out


def _overlay(frame: np.ndarray[Any, Any], lines: list[str]) -> np.ndarray[Any, Any]:
    from PIL import Image, ImageDraw, ImageFont

    img = Image.fromarray(frame)
    draw = ImageDraw.Draw(img, "RGBA")
    font = ImageFont.load_default(size=22)
    pad, step = 10, 28
    width = max(int(draw.textlength(line, font=font)) for line in lines) + 2 * pad
    draw.rectangle((0, 0, width, pad + step * len(lines)), fill=(0, 0, 0, 150))
    for i, line in enumerate(lines):
        draw.text((pad, pad // 2 + step * i), line, font=font, fill=(255, 255, 255, 255))
    return np.asarray(img)


def _render(params: Params, q: np.ndarray[Any, Any], path: Path, fps: int, speed: float) -> Path:
    import imageio.v2 as imageio
    import mujoco

    from ..sim.model import compile_model

    model = compile_model(params)  # its offscreen buffer holds WIDTH x HEIGHT; the slider-cranks hidden
    data = mujoco.MjData(model)
    renderer = mujoco.Renderer(model, HEIGHT, WIDTH)
    n_q = len(replay_columns(params))
    t = q[:, 0]
    centre, distance = framing(q[:, 1])
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.distance, cam.elevation, cam.azimuth = distance, -6.0, 90.0
    cam.lookat[:] = (centre, 0.0, 0.5)
    frames = np.arange(t[0], t[-1], speed / fps)
    try:
        with atomic_path(path) as tmp:
            writer: Any = imageio.get_writer(tmp, fps=fps, codec="libx264", quality=7, macro_block_size=8)
            with writer:
                for tf in frames:
                    k = min(int(np.searchsorted(t, tf)), t.size - 1)
                    data.qpos[:] = q[k, 1:n_q]
                    mujoco.mj_forward(model, data)
                    renderer.update_scene(data, camera=cam)
                    v, steps = q[k, n_q], int(q[k, n_q + 1])
                    text = [
                        f"t = {t[k]:5.2f} s" + (f"  (x{speed:g})" if speed != 1 else ""),
                        f"current v_x = {v:+.3f} m/s",
                        f"steps: {steps}",
                    ]
                    writer.append_data(_overlay(renderer.render(), text))
    finally:
        renderer.close()
    return path


def main(argv: list[str]) -> int:
    """``python -m aquawalk.experiments.video PARAMS.toml REPLAY.npy OUT.mp4 FPS SPEED``."""
    params_file, replay, out, fps, speed = argv
    q = np.load(replay)
    params = load_params(params_file)
    columns = replay_columns(params) + OVERLAY_COLUMNS
    if q.ndim != 2 or q.shape[1] != len(columns):
        print(f"{replay}: expected columns {', '.join(columns)}", file=sys.stderr)
        return 2
    _render(params, q, Path(out), int(fps), float(speed))
    return 0


assert set(REPLAY_COLUMNS) <= set(LOG_COLUMNS)

if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
