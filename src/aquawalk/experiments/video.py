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
from ..files import atomic_path
from ..params import Params, load_params
from .runner import LOG_COLUMNS, RunLog

#: the log columns the replay needs: trunk position and joint positions (qpos order)
REPLAY_COLUMNS: tuple[str, ...] = ("t", "x", "z", "Q1", "L1", "Q2", "L2")


class VideoError(AquawalkError):
    """Rendering is not available here (no OpenGL back-end, no ffmpeg)."""


def render_video(params: Params, log: RunLog, path: str | Path, *, fps: int = 30, speed: float = 1.0) -> Path:
    """Replay ``log`` (trunk and joint positions) in the twin and write an MP4 at ``fps``.

    ``speed`` > 1 plays faster than real time. Rendered offscreen in a child process with
    ``MUJOCO_GL`` (default ``egl``); raises :class:`VideoError` with the reason when it cannot.
    """
    out = Path(path)
    with tempfile.TemporaryDirectory(prefix="aquawalk-video-") as tmp:
        params_file = Path(tmp) / "params.toml"
        params_file.write_text(params.to_toml(), encoding="utf-8")
        replay = Path(tmp) / "replay.npy"
        np.save(replay, np.column_stack([log[c] for c in REPLAY_COLUMNS]))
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
    return out


def _render(params: Params, q: np.ndarray[Any, Any], path: Path, fps: int, speed: float) -> Path:
    import imageio.v2 as imageio
    import mujoco

    from ..sim.model import compile_model

    model = compile_model(params)
    model.vis.global_.offwidth = max(int(model.vis.global_.offwidth), 720)
    model.vis.global_.offheight = max(int(model.vis.global_.offheight), 480)
    data = mujoco.MjData(model)
    renderer = mujoco.Renderer(model, 480, 720)
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.distance, cam.elevation, cam.azimuth = 1.9, -8.0, 90.0
    t = q[:, 0]
    frames = np.arange(t[0], t[-1], speed / fps)
    try:
        with atomic_path(path) as tmp:
            writer: Any = imageio.get_writer(tmp, fps=fps, codec="libx264", quality=7, macro_block_size=8)
            with writer:
                for tf in frames:
                    k = min(int(np.searchsorted(t, tf)), t.size - 1)
                    data.qpos[:] = q[k, 1:]
                    mujoco.mj_forward(model, data)
                    cam.lookat[:] = (data.qpos[0], 0.0, 0.45)
                    renderer.update_scene(data, camera=cam)
                    writer.append_data(renderer.render())
    finally:
        renderer.close()
    return path


def main(argv: list[str]) -> int:
    """``python -m aquawalk.experiments.video PARAMS.toml REPLAY.npy OUT.mp4 FPS SPEED``."""
    params_file, replay, out, fps, speed = argv
    q = np.load(replay)
    if q.ndim != 2 or q.shape[1] != len(REPLAY_COLUMNS):
        print(f"{replay}: expected columns {', '.join(REPLAY_COLUMNS)}", file=sys.stderr)
        return 2
    _render(load_params(params_file), q, Path(out), int(fps), float(speed))
    return 0


assert set(REPLAY_COLUMNS) <= set(LOG_COLUMNS)

if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
