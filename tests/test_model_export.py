"""The exported MJCF (``aquawalk model --out DIR``) as a MuJoCo user meets it: it renders offscreen at
the sizes the toolkit uses, the hips' slider-crank rods are not drawn, and it says where the water is."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import mujoco
import pytest

from aquawalk.cli.main import main
from aquawalk.experiments.video import HEIGHT, WIDTH

#: run with MUJOCO_GL set (MuJoCo picks its OpenGL back-end at import, as the video does): renders
#: the written scene at 480 x 800 with the default visual options, and once more with the
#: slider-crank geoms MuJoCo adds removed from the scene
_RENDER = r"""
import json, sys
import mujoco, numpy as np
m = mujoco.MjModel.from_xml_path(sys.argv[1])
d = mujoco.MjData(m)
mujoco.mj_resetDataKeyframe(m, d, 0)
mujoco.mj_forward(m, d)
r = mujoco.Renderer(m, 480, 800)
r.update_scene(d, camera="side")
geoms = [r.scene.geoms[i] for i in range(r.scene.ngeom)]
crank = [g for g in geoms if g.objtype == mujoco.mjtObj.mjOBJ_ACTUATOR]
shown = r.render().copy()
for g in crank:
    g.size[:] = 0.0
    g.rgba[3] = 0.0
bare = r.render().copy()
r.close()
print(json.dumps({
    "shape": list(shown.shape),
    "crank_geoms": len(crank),
    "crank_alpha": [float(g.rgba[3]) for g in crank],
    "pixels_differing": int((shown != bare).any(axis=2).sum()),
    "lit_pixels": int((shown.max(axis=2) > 0).sum()),
}))
"""


def _render(scene: Path) -> dict[str, object]:
    """The child's measurements, with the first OpenGL back-end that works here (else skip)."""
    reasons = []
    for backend in ("egl", "osmesa"):
        env = dict(os.environ, MUJOCO_GL=backend)
        r = subprocess.run(
            [sys.executable, "-c", _RENDER, str(scene)], capture_output=True, text=True, env=env, timeout=120
        )
        if r.returncode == 0:
            out: dict[str, object] = json.loads(r.stdout)
            return out
        last = r.stderr.strip().splitlines()[-1] if r.stderr.strip() else f"exit {r.returncode}"
        reasons.append(f"{backend}: {last}")
    pytest.skip(f"no OpenGL back-end for offscreen rendering here ({'; '.join(reasons)})")


@pytest.mark.parametrize("mount", ["boom", "free"])
def test_exported_scene_renders_480x800_without_the_slider_crank_rods(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], mount: str
) -> None:
    assert main(["model", "--mount", mount, "--out", str(tmp_path)]) == 0
    capsys.readouterr()
    scene = tmp_path / "scene.xml"
    m = mujoco.MjModel.from_xml_path(str(scene))
    # room for the toolkit's video frames and for a 480 x 800 renderer
    assert m.vis.global_.offwidth >= max(WIDTH, 800) and m.vis.global_.offheight >= max(HEIGHT, 480)
    assert m.vis.rgba.slidercrank[3] == 0.0
    res = _render(scene)
    assert res["shape"] == [480, 800, 3]
    assert res["lit_pixels"] > 0
    # MuJoCo still adds a rod and a crank per hip cylinder, but with alpha 0: the picture is the
    # one without them (the model as it was drew 4000+ pixels of them)
    assert res["crank_geoms"] == 4
    assert res["crank_alpha"] == [0.0] * 4
    assert res["pixels_differing"] == 0


def test_exported_robot_says_where_the_water_is(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["model", "--out", str(tmp_path)]) == 0
    capsys.readouterr()
    text = (tmp_path / "robot.xml").read_text(encoding="utf-8")
    head = text[: text.index("<default>")]
    for words in ("mjcb_passive", "aquawalk.water.attach(m, d)", "aquawalk_water_", "aquawalk_current"):
        assert words in head
    m = mujoco.MjModel.from_xml_path(str(tmp_path / "scene.xml"))
    names = {mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_NUMERIC, i) for i in range(m.nnumeric)}
    assert "aquawalk_current" in names and any(n and n.startswith("aquawalk_water_") for n in names)
