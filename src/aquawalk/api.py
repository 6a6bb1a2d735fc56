"""The flat Python API: :func:`walk`, :func:`recover` and :func:`sweep`, each one call.

They run what ``aquawalk walk``, ``aquawalk recover`` and ``aquawalk sweep`` run, take the
parameters as a :class:`~aquawalk.params.Params`, a dict of sections (``{"body": {"mass": 3.0}}``,
merged over the defaults) or the path of a TOML file, and the commands' options as keywords
(``--duration 5`` is ``duration=5``, ``--planner-model terrestrial`` is
``planner_model="terrestrial"``, ``--no-reaction`` is ``reaction=False``). What they return holds
the run:

- ``.summary``: the numbers of the command's ``summary.json`` (a dict; ``fell``, ``distance_m``, ...);
- ``.log``: the run log as a :class:`pandas.DataFrame`, one row per controller period, with the
  columns of ``log.csv`` (:data:`LOG_COLUMNS`, described in docs/logs.md); a sweep's: its rows;
- ``.figures()``: the command's figures as ``{file name: matplotlib Figure}`` (never pyplot: in a
  notebook, a Figure as the last expression of a cell is shown inline);
- ``.save(dir)``: what the command writes into ``--out DIR`` (``summary.json``, the log, the
  figures; the video with ``video=True``), a list of the paths written.

For example, in a notebook::

    import aquawalk

    r = aquawalk.walk(duration=10)             # 10 s of walking on the MuJoCo twin
    r.summary["distance_m"]
    r.log[["t", "x", "uzmp_true", "uzmp_ref"]].describe()
    r.figures()["fig20_com_uzmp_feet"]
    r.save("walk")                             # walk/summary.json, walk/log.csv, walk/fig20_....png

The first closed-loop run on a machine compiles the loop's kernels with numba (one line on
stderr says so; ``aquawalk compile`` or ``make setup`` does it ahead); later runs load them from
the cache.
"""

from __future__ import annotations

import dataclasses
import functools
import os
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

from .api_checks import check_figure_format as _check_figure_format
from .api_checks import choice as _choice
from .api_checks import out_dir as _out_dir
from .api_legs import LeggedRun, four_legged, gait_params, recover_legged, refuse, robot_model, walk_legged
from .errors import ParameterError
from .experiments.runner import LOG_COLUMNS
from .params import Params, load_params

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.figure import Figure

    from .experiments.recover import RecoverResult
    from .experiments.walk import WalkResult
    from .sweep.config import SweepConfig
    from .sweep.runner import SweepRun

#: what the ``params`` argument takes: parameters, a dict of sections merged over the defaults,
#: the path of a TOML parameter file, or None for the defaults (the paper's Table 2)
ParamsLike = Params | Mapping[str, Any] | str | Path | None


def as_params(params: ParamsLike, mount: Literal["boom", "free"] | None = None) -> Params:
    """``params`` as :class:`~aquawalk.params.Params` (see :data:`ParamsLike`), on ``mount`` if given.

    A dict is checked as a parameter file is: unknown keys and values out of range raise
    :class:`~aquawalk.errors.ParameterError` naming the key.
    """
    if params is None:
        out = Params()
    elif isinstance(params, Params):
        out = params
    elif isinstance(params, Mapping):
        out = Params.from_mapping(params)
    elif isinstance(params, (str, os.PathLike)):
        out = load_params(params)
    else:
        raise ParameterError(
            "params", type(params).__name__, "must be Params, a dict of sections or a TOML file path"
        )
    if mount is not None:
        _choice("mount", mount, ("boom", "free"))
        if mount != out.robot.mount:
            out = out.with_overrides(robot={"mount": mount})
    return out


def _thrust_option(thrust: bool | Literal["on", "off"] | None) -> str | None:
    """``thrust`` as ``walk --thrust``'s text (True/"on", False/"off", None: ``[thrust]``)."""
    if thrust is None or thrust in ("on", "off"):
        return thrust
    if isinstance(thrust, bool):
        return "on" if thrust else "off"
    raise ParameterError("thrust", thrust, "must be True, False, 'on', 'off' or None")


def _check_seed(seed: int) -> int:
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ParameterError("seed", seed, "must be an integer >= 0")
    return seed


@dataclasses.dataclass(frozen=True, eq=False)
class _Experiment:
    """What :class:`Walk` and :class:`Recovery` share: the summary, the log, saving."""

    #: the parameters of the twin (the truth the robot walked in)
    params: Params
    #: the numbers of ``summary.json`` (as ``aquawalk walk --json`` prints them)
    summary: dict[str, Any]

    #: the experiment's name: the command, and the stem of its video
    kind = ""

    @property
    def _run_log(self) -> Any:
        raise NotImplementedError

    @functools.cached_property
    def log(self) -> pd.DataFrame:
        """The run log, one row per controller period (4 ms by default), SI units: the columns of
        ``log.csv`` in its order (:data:`LOG_COLUMNS`; docs/logs.md says what each one is)."""
        frame: pd.DataFrame = self._run_log.to_frame()
        return frame

    def figures(self) -> dict[str, Figure]:
        """The experiment's figures, ``{file name (no suffix): matplotlib Figure}``."""
        raise NotImplementedError

    def save(
        self,
        dir: str | Path,
        *,
        log_format: Literal["csv", "parquet", "mcap"] = "csv",
        figure_format: Literal["png", "svg", "pdf"] = "png",
        video: bool = False,
    ) -> list[Path]:
        """Write what ``aquawalk walk|recover --out DIR`` writes into ``dir`` (created if needed):
        ``summary.json``, ``log.<log_format>``, the figures as ``<name>.<figure_format>`` and, with
        ``video=True``, the MP4 (``walk.mp4``, ``recover.mp4``; needs offscreen OpenGL). Returns the
        paths written.
        """
        from .cli.experiments import LOG_FORMATS, VIDEO_NAMES, write_log
        from .figures import save_figures
        from .files import write_json

        _choice("log_format", log_format, LOG_FORMATS)
        _check_figure_format(figure_format)
        out = _out_dir(dir)
        summary: dict[str, Any] = {**self.summary, "logs": [], "figures": []}
        summary_path = out / "summary.json"
        write_json(summary_path, summary)  # first, as the command: then the log, the figures
        summary["logs"] = write_log(
            self._run_log, out, log_format, self.params, summary.get("provenance", {})
        )
        write_json(summary_path, summary)
        summary["figures"] = [str(p) for p in save_figures(self.figures(), out, figure_format).values()]
        written = [Path(p) for p in (*summary["logs"], *summary["figures"])]
        if video:
            written.append(self.render_video(out / VIDEO_NAMES[self.kind]))
            summary["video"] = str(written[-1])
        write_json(summary_path, summary)
        return [summary_path, *written]

    def render_video(self, path: str | Path) -> Path:
        """An MP4 of the run replayed in the twin (offscreen: needs EGL or OSMesa, and ffmpeg)."""
        from .experiments.video import render_video, replay_speed

        log, s = self._run_log, self.summary
        fall = (str(s["fall_reason"]), float(s["duration_s"])) if s.get("fell") else None
        return render_video(self.params, log, path, speed=replay_speed(log), fall=fall)


@dataclasses.dataclass(frozen=True, eq=False)
class Walk(_Experiment):
    """A walk of the twin (experiment 1, Figs 20-22): what :func:`walk` returns."""

    #: the run itself (its controller configuration, gait and the log as arrays)
    result: WalkResult
    kind = "walk"

    @property
    def _run_log(self) -> Any:
        return self.result.run.log

    def figures(self) -> dict[str, Figure]:
        """Figs 20-22 of the walk: ``fig20_com_uzmp_feet``, ``fig21_actuators``, ``fig22_fluid_velocity``."""
        from .experiments.plots import walk_figures

        return walk_figures(self._run_log, self.params)


@dataclasses.dataclass(frozen=True, eq=False)
class Recovery(_Experiment):
    """A balance recovery from pushes of water (experiment 2, Figs 24-27): what :func:`recover` returns."""

    #: the run itself (its controller configuration, the disturbances as records)
    result: RecoverResult
    kind = "recover"

    @property
    def _run_log(self) -> Any:
        return self.result.run.log

    def figures(self) -> dict[str, Figure]:
        """Figs 24-27 of the recovery: ``fig24_fluid_velocity``, ``fig25_uzmp_aux``,
        ``fig26_com_reaction``, ``fig27_actuators``."""
        from .experiments.plots import recover_figures

        return recover_figures(
            self._run_log, self.params, self.result.config.planner_model, self.params.current.pulse_start
        )


def walk(
    params: ParamsLike = None,
    *,
    duration: float = 54.0,
    steps: int | None = None,
    method: Literal["mpc", "mpc-constrained", "preview"] = "mpc",
    speed: float | None = None,
    thrust: bool | Literal["on", "off"] | None = None,
    mount: Literal["boom", "free"] | None = None,
    seed: int = 0,
    progress: Callable[[float], None] | None = None,
    robot: str | Path | None = None,
    gait: Literal["crawl", "trot"] | None = None,
    yaw_rate: float | None = None,
) -> Walk | LeggedRun:
    """Walk the twin in closed loop, as ``aquawalk walk`` does (experiment 1, Figs 20-22).

    With ``robot="quadruped"`` (or ``[robot] model = "quadruped"``) the built-in quadruped walks,
    with ``robot="my_robot.xml"`` your own four-legged MJCF (``--robot``; docs/quadruped.md): the
    result is then a :class:`~aquawalk.api_legs.LeggedRun` (the same ``.summary``, ``.log``,
    ``.figures()``, ``.save(dir)``; a row every 4 ms), ``speed`` and ``gait``, ``yaw_rate`` set
    ``[quadruped.gait]``, ``method`` is ``mpc`` or ``mpc-constrained``, and ``steps``, ``thrust``
    and ``mount`` are the biped's.

    Args:
        params: the robot and its water (:data:`ParamsLike`; default the paper's Table 2).
        duration: simulated time, s (``--duration``).
        steps: number of swings (``--steps``; default as many as fit in ``duration``).
        method: the pattern generator (``--method``).
        speed: a gait of this mean speed while stepping, m/s (``--speed``; default ``[gait]``).
        thrust: use the thrusters of ``[robot.thrusters]`` (``--thrust on|off``; default ``[thrust]``).
        mount: ``"boom"`` (the prototype's rig holds the pitch) or ``"free"`` (``--mount``).
        seed: the sensor-noise seed (``--seed``).
        progress: called with the simulated time (s) about every simulated second.
        robot: ``"biped"`` (the paper's), ``"quadruped"`` or an MJCF file (``--robot``).
        gait: a four-legged robot's gait, ``"crawl"`` or ``"trot"`` (``--gait``).
        yaw_rate: a four-legged robot's turn, rad/s (``--yaw-rate``).

    Returns:
        A :class:`Walk` (a four-legged robot's: a :class:`~aquawalk.api_legs.LeggedRun`):
        ``.summary`` (``fell``, ``fall_reason``, ``distance_m``, ``steps_taken``,
        ``mean_speed_mps``, ``uzmp_rms_error_m``, ...), ``.log``, ``.figures()``, ``.save(dir)``.

    Raises:
        ParameterError: a parameter or an option out of its range, named (also a ValueError).
    """
    from .cli.experiments import PLANNER_METHODS
    from .control.controller import ControllerConfig
    from .experiments.speed import walk_options
    from .experiments.walk import run_walk
    from .provenance import provenance

    p, robot_file = robot_model(as_params(params), robot)
    if four_legged(p, robot_file):
        refuse([("steps", steps, None), ("thrust", thrust, None), ("mount", mount, None)])
        p = gait_params(p, method, gait, speed, yaw_rate)
        return walk_legged(
            p, robot_file, _duration(duration), _check_seed(seed), progress, _params_file(params)
        )
    refuse_legged_options([("gait", gait), ("yaw_rate", yaw_rate)])
    _choice("method", method, PLANNER_METHODS)
    p = walk_options(as_params(p, mount), speed, _thrust_option(thrust))
    res = run_walk(
        p,
        duration_s=_duration(duration),
        n_steps=steps,
        config=ControllerConfig(method=method),
        seed=_check_seed(seed),
        progress=progress,
    )
    summary = res.to_json_dict()
    summary["wall_time_s"] = res.run.wall_time_s
    summary["provenance"] = provenance(p, _params_file(params), seed)
    return Walk(params=p, summary=summary, result=res)


def recover(
    params: ParamsLike = None,
    *,
    duration: float = 12.0,
    reaction: bool = True,
    planner_model: Literal["full", "damping-only", "terrestrial", "whole"] = "full",
    fluid_feedforward: bool = False,
    strategy: Literal["paper", "flow-mpc", "footstep-mpc", "upstream", "oracle", "capture"] | None = None,
    method: Literal["mpc", "mpc-constrained", "preview"] = "mpc",
    mount: Literal["boom", "free"] | None = None,
    seed: int = 0,
    progress: Callable[[float], None] | None = None,
    robot: str | Path | None = None,
    push_heading_deg: float | None = None,
) -> Recovery | LeggedRun:
    """Stand in pushes of water and answer them, as ``aquawalk recover`` does (experiment 2, Figs 24-27).

    With ``robot="quadruped"`` or an MJCF file (``--robot``) a four-legged robot stands in the
    pushes, each turned to flow toward ``push_heading_deg`` (``--push-heading-deg``) if given:
    the result is a :class:`~aquawalk.api_legs.LeggedRun`; ``method`` is ``mpc`` or
    ``mpc-constrained``; ``reaction``, ``planner_model``, ``fluid_feedforward``, ``strategy``
    and ``mount`` are the biped's.

    With no pulse in ``[current]`` the pushes are the paper's two (-0.15 m/s at 0 s, -0.2 m/s
    from 5 s, along -x).

    Args:
        params: the robot and its water (:data:`ParamsLike`; default the paper's Table 2).
        duration: simulated time, s (``--duration``).
        reaction: the reaction step of Eq 13-14 (``reaction=False`` is ``--no-reaction``).
        planner_model: the model the planner believes (``--planner-model``).
        fluid_feedforward: feed the sensed flow's Uzmp shift into the planner (``--fluid-feedforward``).
        strategy: how a push is answered (``--strategy``; default ``capture`` on the free mount,
            ``paper`` on the boom).
        method: the pattern generator (``--method``).
        mount: ``"boom"`` or ``"free"`` (``--mount``).
        seed: the sensor-noise seed (``--seed``).
        progress: called with the simulated time (s) about every simulated second.
        robot: ``"biped"`` (the paper's), ``"quadruped"`` or an MJCF file (``--robot``).
        push_heading_deg: a four-legged robot's pushes flow toward this heading, deg (0 = +x).

    Returns:
        A :class:`Recovery` (a four-legged robot's: a :class:`~aquawalk.api_legs.LeggedRun`):
        ``.summary`` (``fell``, ``disturbances`` with each push's
        ``t_start_s``, ``peak_fluid_velocity_mps``, ``uzmp_aux_ref_m``, ``step_back_m``,
        ``recovered_at_s``; ...), ``.log``, ``.figures()``, ``.save(dir)``.

    Raises:
        ParameterError: a parameter or an option out of its range, named (also a ValueError).
    """
    from .cli.experiments import PLANNER_METHODS, PLANNER_MODELS, STRATEGIES
    from .control.controller import ControllerConfig
    from .experiments.recover import run_recover, with_default_pushes
    from .provenance import provenance

    p, robot_file = robot_model(as_params(params), robot)
    if four_legged(p, robot_file):
        refuse(
            [
                ("reaction", None if reaction is True else reaction, "True"),
                ("planner_model", None if planner_model == "full" else planner_model, "'full'"),
                ("fluid_feedforward", fluid_feedforward or None, None),
                ("strategy", strategy, None),
                ("mount", mount, None),
            ]
        )
        p = gait_params(p, method, None, None, None)
        return recover_legged(
            p,
            robot_file,
            _duration(duration),
            push_heading_deg,
            _check_seed(seed),
            progress,
            _params_file(params),
        )
    refuse_legged_options([("push_heading_deg", push_heading_deg)])
    _choice("method", method, PLANNER_METHODS)
    _choice("planner_model", planner_model, PLANNER_MODELS)
    if strategy is not None:
        _choice("strategy", strategy, STRATEGIES)
    p = as_params(p, mount)
    cfg = ControllerConfig(
        method=method,
        planner_model=planner_model,
        reaction=bool(reaction),
        fluid_feedforward=bool(fluid_feedforward),
        strategy=strategy,
    )
    res = run_recover(
        p, duration_s=_duration(duration), config=cfg, seed=_check_seed(seed), progress=progress
    )
    summary = res.to_json_dict()
    summary["wall_time_s"] = res.run.wall_time_s
    summary["provenance"] = provenance(p, _params_file(params), seed)
    return Recovery(params=with_default_pushes(p), summary=summary, result=res)


def _duration(duration: Any) -> float:
    from .cli.experiments import check_duration

    return check_duration("duration", duration)


def refuse_legged_options(options: list[tuple[str, Any]]) -> None:
    """Raise on the first of ``options`` (name, value) given for the biped."""
    for name, value in options:
        if value is not None:
            raise ParameterError(name, value, "only with a four-legged robot (robot='quadruped' or a .xml)")


def _params_file(params: ParamsLike) -> str | None:
    return str(params) if isinstance(params, (str, os.PathLike)) else None


@dataclasses.dataclass(frozen=True, eq=False)
class Sweep:
    """A finished (or stopped) sweep stored in :attr:`out`: what :func:`sweep` returns."""

    #: the sweep's folder (``rows/``, ``summary.json``, ``robustness.png``)
    out: Path
    #: the checked sweep: its axes, scenario and parameters
    config: SweepConfig
    #: what the run did (cases run, skipped, lost; interrupted)
    result: SweepRun

    @property
    def summary(self) -> dict[str, Any]:
        """The numbers of ``summary.json``: ``cases_total``, ``cases_done``, ``cases_failed``,
        ``success_rate``, ``max_recoverable_push_mps`` (per push duration), ..."""
        return self.result.summary

    @functools.cached_property
    def log(self) -> pd.DataFrame:
        """The sweep's rows, one per case (its inputs, its outcome, ``error``), sorted by ``case_id``."""
        from .sweep.store import RowStore

        return RowStore(self.out).read_rows()

    def figures(self) -> dict[str, Figure]:
        """``{"robustness": Figure}``: success over push x duration and over each model-error axis
        swept; with ``"envelope"`` (the strongest current survived per heading) for scenario
        ``quadruped-current``."""
        from .sweep.summary import plot_envelope, plot_robustness

        out = {"robustness": plot_robustness(self.log, self.config)}
        if "envelope" in self.summary:
            out["envelope"] = plot_envelope(self.summary["envelope"], self.config)
        return out

    def save(self, dir: str | Path, *, figure_format: Literal["png", "svg", "pdf"] = "png") -> list[Path]:
        """Write ``summary.json``, every row as one ``rows.parquet`` and the figures into ``dir``;
        returns the paths written."""
        from .figures import save_figures
        from .files import write_json, write_with

        _check_figure_format(figure_format)
        out = _out_dir(dir)
        summary_path = out / "summary.json"
        write_json(summary_path, self.summary)
        rows = write_with(out / "rows.parquet", lambda fh: self.log.to_parquet(fh, index=False), binary=True)
        figures = save_figures(self.figures(), out, figure_format).values()
        return [summary_path, rows, *figures]


def sweep(
    config: SweepConfig | Mapping[str, Any] | str | Path,
    *,
    out: str | Path,
    params: ParamsLike = None,
    workers: int | None = None,
    scheduler: str | None = None,
    resume: bool = False,
    progress: Callable[[int], None] | None = None,
) -> Sweep:
    """Run a Monte Carlo sweep of pushes and model errors, as ``aquawalk sweep`` does.

    Every case's row is stored under ``out/rows/`` as soon as its chunk ends, so a stopped sweep
    resumes (``resume=True``) where it stopped; ``out`` must be empty or a sweep's folder.

    Args:
        config: the sweep file (``--config``): its path, a dict of its ``[sweep]`` table (with or
            without the ``"sweep"`` key), or a :class:`~aquawalk.sweep.SweepConfig`.
        out: the sweep's folder (``--out``).
        params: parameters for every case instead of the sweep file's ``params`` (:data:`ParamsLike`).
        workers: local worker processes (``--workers``; default every core).
        scheduler: the address of a Dask scheduler instead (``--scheduler``).
        resume: finish the sweep stored in ``out`` (``--resume``).
        progress: called with the number of rows just stored.

    Returns:
        A :class:`Sweep`: ``.summary``, ``.log`` (the rows), ``.figures()``, ``.save(dir)``.

    Raises:
        ParameterError: a bad key, axis or option, named; AquawalkError: a folder that is not a sweep's.
    """
    from .sweep.config import SweepConfig, config_from_mapping, load_sweep_config
    from .sweep.engines import MAX_WORKERS, DaskEngine, Engine, LocalPoolEngine
    from .sweep.runner import run_sweep

    if isinstance(config, SweepConfig):
        cfg = config
    elif isinstance(config, Mapping):
        cfg = config_from_mapping(config if "sweep" in config else {"sweep": config})
    elif isinstance(config, (str, os.PathLike)):
        cfg = load_sweep_config(config)
    else:
        raise ParameterError(
            "config", type(config).__name__, "must be a SweepConfig, a dict or a sweep file path"
        )
    if params is not None:
        cfg = dataclasses.replace(cfg, params=as_params(params), params_path=_params_file(params))
    if workers is not None and scheduler is not None:
        raise ParameterError("workers", workers, "must be None with a scheduler (one or the other)")
    if workers is not None and (isinstance(workers, bool) or not 1 <= workers <= MAX_WORKERS):
        raise ParameterError("workers", workers, f"must be an integer in [1, {MAX_WORKERS}]")
    if scheduler is not None and not scheduler.strip():
        raise ParameterError("scheduler", scheduler, "must be a Dask scheduler address, e.g. tcp://host:8786")
    engine: Engine = DaskEngine(scheduler) if scheduler is not None else LocalPoolEngine(workers)
    res = run_sweep(cfg, out, engine, resume=resume, progress=progress)
    return Sweep(out=Path(out), config=cfg, result=res)


__all__ = [
    "LOG_COLUMNS",
    "ParamsLike",
    "Recovery",
    "Sweep",
    "Walk",
    "as_params",
    "recover",
    "sweep",
    "walk",
]
