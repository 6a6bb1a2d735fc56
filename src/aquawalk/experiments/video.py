"""Offscreen MP4 of a run, rendered by MuJoCo (EGL or OSMesa through Mesa) from its log.

MuJoCo picks its OpenGL back-end (``MUJOCO_GL``) when it is first imported, and a back-end
that cannot load breaks the import itself. The video is therefore rendered in a child process
(``python -m aquawalk.experiments.video``) with ``MUJOCO_GL=egl`` unless the caller chose
another: the run that made the log never depends on OpenGL, and a machine without it gets a
clear :class:`VideoError` instead of a crash.
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
import tempfile
from collections.abc import Mapping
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

#: the camera's azimuth and elevation, degrees: turned off the pure side view (90°) so that the boom,
#: which leaves the trunk along y, shows beside the trunk instead of straight behind it
CAMERA_AZIMUTH_DEG = 125.0
CAMERA_ELEVATION_DEG = -28.0
#: a current stronger than this is a push: marked on the frame while it lasts, m/s
PUSH_MARK_MPS = 0.01
#: the water's particles: spacing along x and z (m), their sphere's radius (m), the plane they lie
#: in behind the legs (y, m); they move with the current, so their speed is the current's
PARTICLE_SPACING_M = 0.12
PARTICLE_RADIUS_M = 0.006
PARTICLE_Y_M = 0.25
#: after a fall the last frame is held this long with the fall's label, s (video time)
FALL_HOLD_S = 2.0
#: the overlay's flow arrow: pixels per m/s
ARROW_PX_PER_MPS = 800.0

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


#: a run longer than this (s) is replayed :data:`LONG_RUN_SPEED` times faster than real time
LONG_RUN_S = 20.0
#: replay speed of a long run (``walk --video``, ``recover --video``)
LONG_RUN_SPEED = 4.0


def replay_speed(log: RunLog | Mapping[str, Any]) -> float:
    """How much faster than real time a run's video plays: :data:`LONG_RUN_SPEED` past
    :data:`LONG_RUN_S` simulated, else 1."""
    return LONG_RUN_SPEED if float(log["t"][-1]) > LONG_RUN_S else 1.0


def render_video(
    params: Params,
    log: RunLog,
    path: str | Path,
    *,
    fps: int = 30,
    speed: float = 1.0,
    fall: tuple[str, float] | None = None,
) -> Path:
    """Replay ``log`` (trunk and joint positions) in the twin and write an MP4 at ``fps``.

    A fixed camera, turned off the side view so that the boom shows, frames the whole run; the
    water is drawn as particles carried by the current (their speed is the current's); the overlay
    gives the mount, the time, the current's velocity with an arrow, the swings begun, and a mark
    while a push (a current stronger than :data:`PUSH_MARK_MPS`) lasts. ``fall``: the run's
    ``(fall_reason, time in s)``; its last frame is then held :data:`FALL_HOLD_S` with the fall's
    label. ``speed`` > 1 plays faster than real time. Rendered offscreen in a child process with
    ``MUJOCO_GL`` (default ``egl``); raises :class:`VideoError` with the reason when it cannot.
    """
    out = Path(path)
    with tempfile.TemporaryDirectory(prefix="aquawalk-video-") as tmp:
        params_file = Path(tmp) / "params.toml"
        params_file.write_text(params.to_toml(), encoding="utf-8")
        replay = Path(tmp) / "replay.npy"
        shown = np.column_stack([log["current_x"], step_count(log)])
        np.save(replay, np.column_stack([*(log[c] for c in replay_columns(params)), shown]))
        args = [str(params_file), str(replay), str(out), str(fps), str(speed)]
        return render_in_child(__name__, args, out, fall)


def render_in_child(module: str, args: list[str], out: Path, fall: tuple[str, float] | None) -> Path:
    """Run ``python -m module ARGS [REASON T]`` (``fall``) with ``MUJOCO_GL`` (default ``egl``):
    the child renders ``out`` offscreen; it is listed in the output folder's manifest here.
    Raises :class:`VideoError` with the child's last line of stderr when it fails."""
    env = dict(os.environ)
    env.setdefault("MUJOCO_GL", "egl")
    cmd = [sys.executable, "-m", module, *args]
    if fall is not None:
        cmd += [fall[0], repr(float(fall[1]))]
    proc = subprocess.run(cmd, env=env, capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        lines = [ln for ln in proc.stderr.strip().splitlines() if ln.strip()]
        reason = lines[-1] if lines else f"exit code {proc.returncode}"
        raise VideoError(
            f"no video (MUJOCO_GL={env['MUJOCO_GL']}): {reason}; offscreen rendering needs Mesa's EGL "
            "(MUJOCO_GL=egl, Debian libegl1) or OSMesa (MUJOCO_GL=osmesa, libosmesa6), and imageio-ffmpeg"
        )
    record_output(out)  # written by the child
    return out


#: the colour of a push's and a fall's banner (RGBA)
BANNER_PUSH = (20, 90, 200, 220)
BANNER_FALL = (200, 20, 20, 230)


def overlay(
    frame: np.ndarray[Any, Any],
    lines: list[str],
    current_mps: float,
    banner: tuple[str, Any] | None,
    direction: tuple[float, float] = (1.0, 0.0),
) -> np.ndarray[Any, Any]:
    """``frame`` with ``lines`` in the top-left corner, an arrow of the current (its length
    :data:`ARROW_PX_PER_MPS` per m/s, pointing with the flow: ``direction`` is where a positive
    ``current_mps`` points on the frame, a unit (right, up) vector; the side view's +x is to the
    right) and, ``banner = (text, colour)``, a banner across the bottom."""
    from PIL import Image, ImageDraw, ImageFont

    img = Image.fromarray(frame)
    draw = ImageDraw.Draw(img, "RGBA")
    font = ImageFont.load_default(size=22)
    pad, step = 10, 28
    width = max(int(draw.textlength(line, font=font)) for line in lines) + 2 * pad
    box_h = pad + step * (len(lines) + 1)
    # the current's arrow: +x is to the right on the frame's side view; its origin right of the
    # label by the longest arrow, so that an arrow against x never crosses the label
    longest = 120
    x0 = pad + int(draw.textlength("flow", font=font)) + 12 + longest
    draw.rectangle((0, 0, max(width, x0 + longest + 2 * pad), box_h), fill=(0, 0, 0, 150))
    for i, line in enumerate(lines):
        draw.text((pad, pad // 2 + step * i), line, font=font, fill=(255, 255, 255, 255))
    y = pad // 2 + step * len(lines) + 12
    length = int(np.clip(ARROW_PX_PER_MPS * current_mps, -longest, longest))
    draw.text((pad, y - 12), "flow", font=font, fill=(160, 210, 255, 255))
    if length:
        # along the unit direction (right, up) on the frame, image rows counting down
        ux, uy = (math.copysign(1.0, length) * c for c in direction)
        tip = (x0 + abs(length) * ux, y - abs(length) * uy)
        draw.line((x0, y, *tip), fill=(160, 210, 255, 255), width=4)
        back = (tip[0] - 10 * ux, tip[1] + 10 * uy)
        side = (7 * uy, 7 * ux)  # across the arrow, on the frame
        draw.polygon(
            (tip, (back[0] - side[0], back[1] - side[1]), (back[0] + side[0], back[1] + side[1])),
            fill=(160, 210, 255, 255),
        )
    else:
        draw.ellipse((x0 - 4, y - 4, x0 + 4, y + 4), fill=(160, 210, 255, 255))
    if banner is not None:
        text, colour = banner
        big = ImageFont.load_default(size=30)
        w = int(draw.textlength(text, font=big)) + 2 * pad
        h = img.height
        draw.rectangle(((img.width - w) // 2, h - 60, (img.width + w) // 2, h - 14), fill=colour)
        draw.text(((img.width - w) // 2 + pad, h - 56), text, font=big, fill=(255, 255, 255, 255))
    return np.asarray(img)


def particle_offsets(t: np.ndarray[Any, Any], current_x: np.ndarray[Any, Any]) -> np.ndarray[Any, Any]:
    """How far the water has carried a particle by each time ``t`` (s): the current ``current_x``
    (m/s) integrated by the trapezoid rule, m."""
    if t.size < 2:
        return np.zeros(t.size)
    v = np.nan_to_num(current_x)
    return np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * np.diff(t))])


def _add_particles(scene: Any, centre: float, half_width: float, offset: float) -> None:
    """The water's particles added to ``scene``: a grid in the plane y = :data:`PARTICLE_Y_M`,
    moved by ``offset`` along x (wrapped over the framed width ``centre ± half_width``, m)."""
    import mujoco

    xs = np.arange(centre - half_width, centre + half_width, PARTICLE_SPACING_M)
    zs = np.arange(0.08, FRAMED_HEIGHT_M, PARTICLE_SPACING_M)
    span = xs[-1] - xs[0] + PARTICLE_SPACING_M if xs.size else 1.0
    mat = np.eye(3).ravel()
    size = np.array([PARTICLE_RADIUS_M, 0.0, 0.0])
    rgba = np.array([0.25, 0.55, 0.95, 0.8], dtype=np.float32)
    for j, z in enumerate(zs):
        stagger = 0.5 * PARTICLE_SPACING_M * (j % 2)
        for x in xs:
            if scene.ngeom >= scene.maxgeom:
                return
            px = xs[0] + (x - xs[0] + offset + stagger) % span
            pos = np.array([px, PARTICLE_Y_M, z])
            mujoco.mjv_initGeom(scene.geoms[scene.ngeom], mujoco.mjtGeom.mjGEOM_SPHERE, size, pos, mat, rgba)
            scene.ngeom += 1


def frame_banner(t_s: float, current_mps: float, fall: tuple[str, float] | None) -> tuple[str, Any] | None:
    """The banner of the frame at ``t_s``: the fall's (its reason and time) from the fall on, else a
    push's while the current is stronger than :data:`PUSH_MARK_MPS`, else none."""
    if fall is not None and t_s >= fall[1] - 1e-9:
        return f"FELL at t = {fall[1]:.2f} s: {fall[0]}", BANNER_FALL
    if abs(current_mps) > PUSH_MARK_MPS:
        return f"PUSH: current {current_mps:+.3f} m/s", BANNER_PUSH
    return None


def _render(
    params: Params,
    q: np.ndarray[Any, Any],
    path: Path,
    fps: int,
    speed: float,
    fall: tuple[str, float] | None = None,
) -> Path:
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
    cam.distance, cam.elevation, cam.azimuth = distance, CAMERA_ELEVATION_DEG, CAMERA_AZIMUTH_DEG
    cam.lookat[:] = (centre, 0.0, 0.5)
    frames = np.arange(t[0], t[-1], speed / fps)
    if fall is not None:  # the fall's moment itself, then its label held on the last frame
        frames = np.concatenate([frames, np.full(max(1, round(FALL_HOLD_S * fps)), t[-1])])
    carried = particle_offsets(t, q[:, n_q])
    half_width = distance * np.tan(np.radians(FOVY_DEG / 2)) * WIDTH / HEIGHT
    mount = "boom mount: the boom (grey rod) holds the pitch"
    if params.robot.mount != "boom":
        mount = "free mount: the boom (grey rod) holds the plane only"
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
                    _add_particles(renderer.scene, centre, half_width, float(carried[k]))
                    text = [
                        mount,
                        f"t = {t[k]:5.2f} s" + (f"  (x{speed:g})" if speed != 1 else ""),
                        f"current v_x = {v:+.3f} m/s",
                        f"steps: {steps}",
                    ]
                    banner = frame_banner(float(t[k]), float(v), fall)
                    writer.append_data(overlay(renderer.render(), text, float(v), banner))
    finally:
        renderer.close()
    return path


def main(argv: list[str]) -> int:
    """``python -m aquawalk.experiments.video PARAMS.toml REPLAY.npy OUT.mp4 FPS SPEED [REASON T]``
    (``REASON T``: the run's fall and its time, s)."""
    params_file, replay, out, fps, speed = argv[:5]
    fall = (argv[5], float(argv[6])) if len(argv) >= 7 else None
    q = np.load(replay)
    params = load_params(params_file)
    columns = replay_columns(params) + OVERLAY_COLUMNS
    if q.ndim != 2 or q.shape[1] != len(columns):
        print(f"{replay}: expected columns {', '.join(columns)}", file=sys.stderr)
        return 2
    _render(params, q, Path(out), int(fps), float(speed), fall)
    return 0


assert set(REPLAY_COLUMNS) <= set(LOG_COLUMNS)

if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
