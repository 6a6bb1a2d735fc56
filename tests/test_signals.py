"""SIGINT, SIGTERM and SIGHUP in every command: one line, exit 128 + signal, summary.json kept."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import psutil
import pytest

from aquawalk.cli.main import main
from aquawalk.files import OUTPUTS_MANIFEST

#: end-to-end runs (processes, closed loops): left out of ``make test-fast``
pytestmark = pytest.mark.slow

AQUAWALK = [sys.executable, "-m", "aquawalk.cli.main"]


def _stderr_lines(text: str) -> list[str]:
    return [ln for ln in text.splitlines() if ln.strip()]


def test_main_imports_nothing_heavy_before_the_handlers() -> None:
    code = (
        "import sys; import aquawalk.cli.main; "
        "print(' '.join(sorted(m for m in sys.modules if m.split('.')[0] in "
        "{'numpy', 'scipy', 'mujoco', 'matplotlib', 'pandas', 'pydantic', 'argparse', 'typing'})))"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert r.stdout.strip() == ""


def _wait_cpu(proc: subprocess.Popen[str], seconds: float) -> None:
    """Wait until the child has used ``seconds`` of CPU (a loaded machine only makes it longer)."""
    child = psutil.Process(proc.pid)
    deadline = time.monotonic() + 180
    while child.cpu_times().user < seconds and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.05)


def _wait_path(proc: subprocess.Popen[str], path: Path) -> None:
    deadline = time.monotonic() + 180
    while not path.exists() and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.01)


def _summary(out: Path) -> dict[str, Any]:
    data: dict[str, Any] = json.loads((out / "summary.json").read_text())
    return data


@pytest.mark.parametrize(("sig", "code"), [(signal.SIGTERM, 143), (signal.SIGHUP, 129)])
def test_a_signal_during_the_walk_keeps_the_log_and_summary(
    tmp_path: Path, walk_startup_cpu_s: float, sig: int, code: int
) -> None:
    proc = subprocess.Popen(
        [*AQUAWALK, "walk", "--duration", "600", "--out", str(tmp_path)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    # past the imports, the set-up and the kernels' cache loads (measured on this machine, with
    # the figures' drawing on top), then a second of simulating (about 25 s simulated)
    _wait_cpu(proc, walk_startup_cpu_s + 1.0)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=180)
    assert proc.returncode == code, err
    assert len(_stderr_lines(err)) == 1 and signal.Signals(sig).name in err, err
    s = _summary(tmp_path)
    assert s["interrupted"] is True and 0.0 < s["duration_s"] < 600.0
    assert len((tmp_path / "log.csv").read_text().splitlines()) > 10
    assert [Path(f).name for f in s["figures"]] == [
        "fig20_com_uzmp_feet.png",
        "fig21_actuators.png",
        "fig22_fluid_velocity.png",
    ]


@pytest.mark.parametrize(("sig", "code"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signal_early_in_the_walk_keeps_a_summary(tmp_path: Path, sig: int, code: int) -> None:
    out = tmp_path / "out"
    proc = subprocess.Popen(
        [*AQUAWALK, "walk", "--duration", "600", "--out", str(out)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    _wait_path(proc, out)  # the output folder exists: the set-up or the first periods are running
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=180)
    assert proc.returncode == code, err
    assert len(_stderr_lines(err)) == 1 and "Traceback" not in err, err
    s = _summary(out)
    assert s["interrupted"] is True and s["duration_s"] < 600.0


@pytest.mark.parametrize("moment", [0.0, 0.15, 0.4])
def test_a_signal_in_the_first_second_is_one_line(tmp_path: Path, moment: float) -> None:
    proc = subprocess.Popen(
        [*AQUAWALK, "walk", "--duration", "600", "--out", str(tmp_path / "o")],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    _wait_cpu(proc, 0.1 + moment)  # past the interpreter's own start-up
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=180)
    assert proc.returncode == 130, err
    assert len(_stderr_lines(err)) == 1 and "interrupted" in err, err


@pytest.mark.parametrize(("sig", "code"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signal_while_the_figures_are_drawn_keeps_the_summary(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch, sig: int, code: int
) -> None:
    import aquawalk.figures as figures

    real = figures.save_figure
    calls: list[str] = []

    def signalled(fig: Any, path: Any, fmt: Any = None) -> Path:
        calls.append(str(path))
        if len(calls) == 2:
            os.kill(os.getpid(), sig)  # delivered while the second figure is written
        return real(fig, path, fmt)

    monkeypatch.setattr(figures, "save_figure", signalled)
    assert main(["walk", "--duration", "1", "--out", str(tmp_path)]) == code
    err = capsys.readouterr().err
    assert len(_stderr_lines(err)) == 1 and signal.Signals(sig).name in err, err
    s = _summary(tmp_path)
    assert s["interrupted"] is True and s["duration_s"] == pytest.approx(1.0, abs=0.01)
    assert [Path(f).name for f in s["figures"]] == ["fig20_com_uzmp_feet.png"]
    assert (tmp_path / "log.csv").exists()
    # no temporary left (the list of the run's outputs is the one hidden file)
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == [OUTPUTS_MANIFEST]


def test_a_failed_video_keeps_the_summary(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    import aquawalk.experiments.video as video

    def broken(*args: Any, **kwargs: Any) -> Path:
        raise video.VideoError("no video (MUJOCO_GL=egl): no back-end")

    monkeypatch.setattr(video, "render_video", broken)
    assert main(["walk", "--duration", "1", "--video", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert _stderr_lines(err) == ["aquawalk walk: error: no video (MUJOCO_GL=egl): no back-end"]
    s = _summary(tmp_path)
    assert s["fell"] is False and len(s["figures"]) == 3 and "no back-end" in s["error"]


def test_nohup_keeps_sighup_ignored(tmp_path: Path) -> None:
    proc = subprocess.Popen(
        ["nohup", *AQUAWALK, "walk", "--duration", "2", "--out", str(tmp_path)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    _wait_path(proc, tmp_path / "summary.json")
    proc.send_signal(signal.SIGHUP)
    proc.communicate(timeout=180)
    assert proc.returncode == 0
    assert _summary(tmp_path)["interrupted"] is False


def test_a_closed_stdout_is_quiet() -> None:
    proc = subprocess.Popen(
        [*AQUAWALK, "params", "--defaults"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    assert proc.stdout is not None and proc.stderr is not None
    assert proc.stdout.readline().startswith("#")
    proc.stdout.close()  # as `| head -1` does
    err = proc.stderr.read()
    assert proc.wait(timeout=60) == 0
    assert err == ""


def test_a_signal_swallowed_by_a_callback_is_delivered_again() -> None:
    """A signal whose exception is raised inside a weakref callback (where Python only reports it,
    as when a signal lands in the middle of an import) still stops the command."""
    import weakref

    from aquawalk.cli import signals

    restore = signals.install()
    try:

        class Thing:
            pass

        thing = Thing()

        def gone(_ref: object) -> None:
            os.kill(os.getpid(), signal.SIGINT)
            for _ in range(100):  # the handler runs here, inside the callback
                time.sleep(0.001)

        ref = weakref.ref(thing, gone)
        with pytest.raises(signals.Interrupted):
            del thing
            for _ in range(1000):
                time.sleep(0.001)
        assert ref() is None
        assert signals.received() == signal.SIGINT
    finally:
        restore()


_SIGNAL_IN_IMPORT = """
import signal, sys
fired = []


def hook(event, args):  # the signal lands while MuJoCo's compiled bindings initialize
    if event == "import" and args[0] == "mujoco._enums" and not fired:
        fired.append(True)
        signal.raise_signal(signal.SIGTERM)


sys.addaudithook(hook)
from aquawalk.cli.main import main

sys.argv = ["aquawalk", *sys.argv[1:]]
code = main()
assert fired, "mujoco was not imported"
sys.exit(code)
"""


@pytest.mark.parametrize("command", ["params", "walk"])
def test_a_signal_while_mujoco_is_imported_is_one_line(tmp_path: Path, command: str) -> None:
    """The loader turns the handler's exception into ``ImportError: initialization failed``; the
    command still ends as interrupted, in one line, with 143."""
    params = tmp_path / "p.toml"
    params.write_text("")
    argv = (
        ["params", "--check", str(params)]
        if command == "params"
        else ["walk", "--duration", "1", "--out", str(tmp_path / "o")]
    )
    r = subprocess.run(
        [sys.executable, "-c", _SIGNAL_IN_IMPORT, *argv], capture_output=True, text=True, timeout=180
    )
    assert r.returncode == 143, r.stderr
    assert _stderr_lines(r.stderr) == ["aquawalk: interrupted (SIGTERM)"], r.stderr


_SIGNAL_AT_THE_END = """
import atexit, os, signal, sys
from aquawalk.cli.main import main

sys.argv = ["aquawalk", "params", "--defaults"]
code = main()
where, signum = os.environ["WHERE"], int(os.environ["SIG"])
if where == "returned":
    os.kill(os.getpid(), signum)  # once the command has chosen its exit code
else:
    atexit.register(os.kill, os.getpid(), signum)  # in an exit handler of the interpreter's
sys.exit(code)
"""


@pytest.mark.parametrize("where", ["returned", "exit_handler"])
@pytest.mark.parametrize(("sig", "code"), [(signal.SIGINT, 130), (signal.SIGTERM, 143), (signal.SIGHUP, 129)])
def test_a_signal_in_the_last_instructions_is_one_line(where: str, sig: int, code: int) -> None:
    env = {**os.environ, "WHERE": where, "SIG": str(int(sig))}
    r = subprocess.run(
        [sys.executable, "-c", _SIGNAL_AT_THE_END], capture_output=True, text=True, timeout=120, env=env
    )
    assert r.stdout.startswith("#")  # the command's output is complete
    assert r.returncode == code, r.stderr
    (line,) = _stderr_lines(r.stderr)
    assert line.startswith(f"aquawalk: interrupted ({signal.Signals(sig).name})"), line


def test_a_sweep_under_nohup_keeps_sighup_ignored(tmp_path: Path) -> None:
    config = tmp_path / "sweep.toml"
    config.write_text(
        '[sweep]\nscenario = "recover"\npeak_velocity_mps = [-0.1, -0.2, -0.3]\nduration_s = [1.0]\n'
        "reaction = [true, false]\nduration_after_s = 2.0\n"
    )
    out = tmp_path / "out"
    proc = subprocess.Popen(
        ["nohup", *AQUAWALK, "sweep", "--config", str(config), "--out", str(out), "--workers", "1"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.monotonic() + 180
    while not list((out / "rows").glob("*.parquet")) and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.01)
    running = proc.poll() is None
    proc.send_signal(signal.SIGHUP)
    _, err = proc.communicate(timeout=180)
    assert running, "the sweep ended before the signal: make it longer"
    assert proc.returncode == 0, err
    assert _summary(out)["cases_done"] == 6
