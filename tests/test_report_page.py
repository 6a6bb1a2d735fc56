"""The demo's report page, rendered in headless Chromium: every image and video loads, nothing
overflows at 800 px, and the page has its summary, contents, provenance and files."""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
from pathlib import Path

import pytest

from aquawalk.cli.demo_steps import run_demo
from aquawalk.experiments.recover import run_recover, with_default_pushes
from aquawalk.experiments.video import VideoError, render_video
from aquawalk.params import Params

#: end-to-end runs (processes, closed loops): left out of ``make test-fast``
pytestmark = pytest.mark.slow

#: appended to a copy of the page: waits for every image and video, then writes what it found
_CHECK_SCRIPT = """
<script>
window.addEventListener("load", async () => {
  const media = [...document.querySelectorAll("video")].map(v => new Promise(done => {
    if (v.readyState >= 1) return done();
    v.addEventListener("loadedmetadata", done); v.addEventListener("error", done);
  }));
  await Promise.all(media);
  const width = document.documentElement.clientWidth;
  const r = {
    width: width,
    scrollWidth: document.documentElement.scrollWidth,
    images: [...document.images].map(i => [i.getAttribute("src"), i.complete && i.naturalWidth > 0]),
    videos: [...document.querySelectorAll("video")]
      .map(v => [v.getAttribute("src"), v.readyState >= 1 && !v.error]),
    links: [...document.querySelectorAll("a[href]")].map(a => a.getAttribute("href"))
      .filter(h => !h.startsWith("#")),
    verdicts: [...document.querySelectorAll("td.verdict")].map(e => e.textContent),
    wide: [...document.body.querySelectorAll("*")]
      .filter(e => e.getBoundingClientRect().right > width + 0.5)
      .map(e => e.tagName + (e.id ? "#" + e.id : "")),
    scrolled: [...document.querySelectorAll(".table-wrap")]
      .filter(e => e.scrollWidth > e.clientWidth + 0.5)
      .map(e => e.textContent.slice(0, 60)),
  };
  const pre = document.createElement("pre");
  pre.id = "aquawalk-check";
  pre.textContent = JSON.stringify(r);
  document.body.appendChild(pre);
});
</script>
"""


def _chromium() -> str | None:
    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    return None


@pytest.fixture(scope="module")
def demo(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The demo's page (``aquawalk demo --no-video``: its full videos take minutes on two cores to
    render), with a section holding two short clips of the same kind."""
    out = tmp_path_factory.mktemp("demo")
    ctx = run_demo(out, Params(), video=False)
    s = ctx.report.section("Clips", intro="Short clips rendered like the demo's videos.")
    res = run_recover(Params(), duration_s=1.0)
    for name in ("clip_a.mp4", "clip_b.mp4"):
        try:
            s.video(render_video(with_default_pushes(Params()), res.run.log, out / name, fps=5), name)
        except VideoError:  # no OpenGL back-end here: the page is checked without videos
            break
    ctx.report.write()
    return out


def _render(page: Path, width: int) -> dict[str, object]:
    browser = _chromium()
    if browser is None:
        pytest.skip("no Chromium here (make setup-browser installs Debian's chromium where apt and root are)")
    probe = page.with_name(f".check-{width}.html")
    probe.write_text(page.read_text(encoding="utf-8").replace("</body>", _CHECK_SCRIPT + "</body>"))
    cmd = [
        browser,
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--hide-scrollbars",
        "--allow-file-access-from-files",
        "--autoplay-policy=no-user-gesture-required",
        f"--window-size={width},1000",
        "--virtual-time-budget=20000",
        "--dump-dom",
        probe.as_uri(),
    ]
    env = dict(os.environ, HOME=str(page.parent))
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=180, env=env, check=False)
    probe.unlink()
    m = re.search(r'<pre id="aquawalk-check">(.*?)</pre>', proc.stdout, re.S)
    assert m, f"the check did not run: {proc.stderr[-2000:]}"
    import html

    result: dict[str, object] = json.loads(html.unescape(m.group(1)))
    return result


def test_demo_summary_and_page(demo: Path) -> None:
    page = (demo / "index.html").read_text(encoding="utf-8")
    summary = json.loads((demo / "summary.json").read_text())
    assert summary["analysis"]["slip_velocity_limit_mps"] == pytest.approx(0.3408, abs=1e-4)
    assert "Balance strategies" in page
    names = ["paper", "flow-mpc", "footstep-mpc", "upstream", "oracle", "capture"]
    for mount in ("boom", "free"):
        assert [r["strategy"] for r in summary["strategies"][mount]] == names
    # the small grid: every strategy on both mounts, its strongest pushes among the grid's
    grid = summary["strategies"]["grid"]
    assert [(r["mount"], r["strategy"]) for r in grid] == [(m, n) for m in ("boom", "free") for n in names]
    for r in grid:
        for v in r["max_survived_push_mps"].values():
            assert v is None or v < 0.0
    assert "<meta name='viewport'" in page
    # the summary table comes before the contents, the contents before the first section
    assert page.index("id='summary'") < page.index("id='contents'") < page.index("<section")
    # every section is in the contents, and every link of the contents has its anchor
    for anchor in re.findall(r"<li><a href='#([^']+)'>", page):
        assert f"id='{anchor}'" in page
    # provenance: version, digest, seed; the files are linked
    assert summary["provenance"]["aquawalk_version"] in page
    assert summary["provenance"]["params_digest"] in page
    for rel in ("summary.json", "walk/log.csv", "recover/log.csv", "model/scene.xml"):
        assert f"href='{rel}'" in page
        assert (demo / rel).is_file()
    # walk and recover figures under the names aquawalk walk / recover use
    for rel in ("walk/fig20_com_uzmp_feet.png", "recover/fig25_uzmp_aux.png"):
        assert f"src='{rel}'" in page


def test_summary_verdicts_boom_and_speed(demo: Path) -> None:
    """Every summary row has a verdict; the boom's rows say held by the boom with the run's largest
    boom moment; the walking speed row is the steady stepping speed; every relative link resolves."""
    from aquawalk.report import VERDICTS

    page = (demo / "index.html").read_text(encoding="utf-8")
    summary = json.loads((demo / "summary.json").read_text())
    table = page[page.index("id='summary'") : page.index("id='contents'")]
    rows = re.findall(r"<tr>(.*?)</tr>", table, re.S)[1:]
    verdicts = [re.search(r"class='verdict verdict-[^']+'>([^<]*)<", r) for r in rows]
    assert rows and all(v is not None and v.group(1) in VERDICTS for v in verdicts)
    walk, recover = summary["walk"], summary["recover"]
    assert walk["mount"] == "boom" and not walk["fell"]
    for m in (walk, recover):
        moment = f"held by the boom (up to {m['boom_pitch_moment_max_nm']:.3g} N m)"
        assert moment in table
    assert table.count(">held by the boom<") == 2
    speed = f"{walk['steady_stepping_speed_mps']:.3g}"
    assert re.search(r"stepping speed \(steady steps\)</a></td><td class='num'>" + re.escape(speed), table)
    assert f"{walk['mean_speed_mps']:.3g}" not in table  # the mean with standing is not compared
    # numbers at 3 significant figures
    cells = re.findall(r"class='num'>−?(\d[\d.]*)<", table)
    assert cells

    def significant(number: str) -> int:
        digits = number.replace(".", "").lstrip("0")
        return len(digits if "." in number else digits.rstrip("0"))

    assert [c for c in cells if significant(c) > 3] == []
    # every relative link resolves from the report's folder, doc references among them
    hrefs = set(re.findall(r"href='([^'#][^']*)'", page))
    assert any(h.startswith("docs/") for h in hrefs)
    assert [h for h in hrefs if not (demo / h).is_file()] == []
    # no doc named in plain text: every "docs/NAME.md" of the page is inside a link
    unlinked = re.sub(r"<a [^>]*>.*?</a>", "", page, flags=re.S)
    assert re.findall(r"docs/[\w-]+\.md", unlinked) == []


@pytest.mark.parametrize("width", [800, 1600])
def test_page_in_chromium(demo: Path, width: int) -> None:
    r = _render(demo / "index.html", width)
    images = r["images"]
    assert isinstance(images, list) and len(images) >= 12
    assert [src for src, ok in images if not ok] == []
    assert r["scrollWidth"] == r["width"] == width
    verdicts = r["verdicts"]
    assert isinstance(verdicts, list) and verdicts and "held by the boom" in verdicts
    links = r["links"]
    assert isinstance(links, list) and any(h.startswith("docs/") for h in links)
    assert [h for h in links if not (demo / h).is_file()] == []
    assert r["wide"] == []
    assert r["scrolled"] == []
    videos = r["videos"]
    assert isinstance(videos, list)
    assert [src for src, ok in videos if not ok] == []
    if not list(demo.glob("*.mp4")):
        pytest.skip("no video rendered here (no OpenGL back-end): images and layout were checked")
    assert len(videos) >= 2


def test_fall_video_ends_labelled(tmp_path: Path) -> None:
    """A run that fell: the video's last frame carries the red banner of the fall; its first not."""
    import numpy as np

    res = run_recover(Params(), duration_s=1.0)
    fall = ("tipped", float(res.run.duration_s))
    try:
        video = render_video(
            with_default_pushes(Params()), res.run.log, tmp_path / "fall.mp4", fps=5, fall=fall
        )
    except VideoError:
        pytest.skip("no OpenGL back-end here")
    import imageio.v2 as imageio

    reader = imageio.get_reader(video)
    frames = [np.asarray(f) for f in reader]
    reader.close()

    def red(frame: np.ndarray) -> int:
        band = frame[-60:-14].astype(int)
        return int(((band[..., 0] > 170) & (band[..., 1] < 70) & (band[..., 2] < 70)).sum())

    assert red(frames[-1]) > 2000
    assert red(frames[0]) < 50
