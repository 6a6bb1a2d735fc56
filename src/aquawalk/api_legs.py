"""The flat API's four-legged robots: what :func:`aquawalk.walk` and :func:`aquawalk.recover`
run and return with ``robot="quadruped"`` (the built-in quadruped) or ``robot="my_robot.xml"`` (a
user's MJCF), as ``aquawalk walk|recover --robot quadruped|FILE.xml`` do (docs/quadruped.md).
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

from .api_checks import LEG_LOG_FORMATS
from .errors import ParameterError
from .params import Params

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.figure import Figure

    from .quadruped.walk import QuadrupedRun


def robot_model(params: Params, robot: str | Path | None) -> tuple[Params, str | None]:
    """``params`` with ``[robot] model`` of ``robot`` (``"biped"``, ``"quadruped"``: the built-in
    robots) and the MJCF file ``robot`` names otherwise (None for a built-in robot)."""
    if robot is None:
        return params, None
    name = str(robot)
    if name in ("biped", "quadruped"):
        return (params if params.robot.model == name else params.with_overrides(robot={"model": name})), None
    if not name.endswith(".xml") or not Path(name).is_file():
        raise ParameterError("robot", name, "must be 'biped', 'quadruped' or an existing MJCF file (.xml)")
    return params, name


def four_legged(params: Params, robot_file: str | None) -> bool:
    """Whether the run is a four-legged robot's: a user's MJCF or ``[robot] model = "quadruped"``."""
    return robot_file is not None or params.robot.model == "quadruped"


#: how the API names a four-legged robot in its messages
API_LEGS = "robot='quadruped' or a .xml"


def refuse(options: Sequence[tuple[str, Any, str | None]]) -> None:
    """Raise on the first of ``options`` (name, value or None when unset or allowed, what it must
    be or None for "not available") given for a four-legged robot."""
    from .cli.experiments import refuse_biped_options

    refuse_biped_options(options, API_LEGS)


def gait_params(
    params: Params,
    method: str,
    gait: str | None,
    speed: float | None,
    yaw_rate: float | None,
) -> Params:
    """``[quadruped.gait]`` with the keywords given (``method`` ``mpc`` keeps the file's)."""
    from .cli.experiments import quadruped_gait_overrides, quadruped_method_override

    return quadruped_gait_overrides(
        params,
        quadruped_method_override(method, "method", API_LEGS),
        {"gait": gait, "speed": speed, "yaw_rate": yaw_rate},
        {
            "quadruped.gait.gait": "gait",
            "quadruped.gait.speed": "speed",
            "quadruped.gait.yaw_rate": "yaw_rate",
        },
    )


@dataclasses.dataclass(frozen=True, eq=False)
class LeggedRun:
    """A four-legged robot's run: ``.summary``, ``.log``, ``.figures()``, ``.save(dir)``."""

    #: the parameters of the twin (the truth the robot walked in)
    params: Params
    #: the numbers of ``summary.json`` (as ``aquawalk walk|recover --robot ... --json`` prints them)
    summary: dict[str, Any]
    #: the run itself: its log as arrays, the gait plan, the model and its poses
    run: QuadrupedRun
    #: ``"walk"`` or ``"recover"``: the command, and the stem of its video
    kind: str

    @functools.cached_property
    def log(self) -> pd.DataFrame:
        """The run log, a row every 4 ms (:data:`aquawalk.quadruped.walk.LOG_PERIOD_S`), SI units:
        the columns of ``log.csv`` in its order (:data:`aquawalk.quadruped.walk.COLUMNS`,
        docs/quadruped.md)."""
        import pandas as pd

        from .quadruped.walk import COLUMNS

        return pd.DataFrame({c: self.run.log[c] for c in COLUMNS})

    def figures(self) -> dict[str, Figure]:
        """The command's figures: the top view and the walk's (or the pushes') time series."""
        from .quadruped.plots import quadruped_figures, quadruped_recover_figures

        if self.kind == "recover":
            return quadruped_recover_figures(self.run.log, self.run.plan, self.summary["disturbances"])
        return quadruped_figures(self.run.log, self.run.plan)

    def save(
        self,
        dir: str | Path,
        *,
        log_format: Literal["csv", "mcap"] = "csv",
        figure_format: Literal["png", "svg", "pdf"] = "png",
        video: bool = False,
    ) -> list[Path]:
        """Write what the command writes into ``--out DIR``: ``summary.json``, ``log.<log_format>``,
        the figures as ``<name>.<figure_format>`` and, with ``video=True``, ``walk.mp4`` or
        ``recover.mp4`` (a 3/4 view; needs offscreen OpenGL and ffmpeg). Returns the paths written."""
        from .api_checks import check_figure_format, choice, out_dir
        from .cli.experiments import VIDEO_NAMES, quadruped_video, write_quadruped_log
        from .figures import save_figures
        from .files import write_json

        choice("log_format", log_format, LEG_LOG_FORMATS)
        check_figure_format(figure_format)
        out = out_dir(dir)
        summary: dict[str, Any] = {**self.summary, "logs": [], "figures": []}
        summary_path = out / "summary.json"
        write_json(summary_path, summary)
        summary["logs"] = write_quadruped_log(self.run, out, log_format, summary)
        write_json(summary_path, summary)
        summary["figures"] = [str(p) for p in save_figures(self.figures(), out, figure_format).values()]
        written = [Path(p) for p in (*summary["logs"], *summary["figures"])]
        if video:
            written.append(quadruped_video(self.run, out / VIDEO_NAMES[self.kind], summary))
            summary["video"] = str(written[-1])
        write_json(summary_path, summary)
        return [summary_path, *written]


def walk_legged(
    params: Params,
    robot_file: str | None,
    duration: float,
    seed: int,
    progress: Callable[[float], None] | None,
    provenance_file: str | None,
) -> LeggedRun:
    """The walk of a four-legged robot (the built-in quadruped, or the MJCF ``robot_file``)."""
    from .provenance import provenance
    from .quadruped.user_walk import run_user_walk
    from .quadruped.walk import run_quadruped_walk

    if robot_file is not None:
        res = run_user_walk(robot_file, params, duration, progress=progress, seed=seed)
    else:
        res = run_quadruped_walk(params, duration, progress=progress, seed=seed)
    summary = dict(res.summary)
    summary["provenance"] = provenance(params, provenance_file, seed)
    return LeggedRun(params=params, summary=summary, run=res, kind="walk")


def recover_legged(
    params: Params,
    robot_file: str | None,
    duration: float,
    push_heading_deg: float | None,
    seed: int,
    progress: Callable[[float], None] | None,
    provenance_file: str | None,
) -> LeggedRun:
    """A four-legged robot standing in the pushes of ``[current]`` (the paper's two by default),
    turned toward ``push_heading_deg`` if given."""
    from .provenance import provenance
    from .quadruped.recover import pushes_toward, run_quadruped_recover

    true = pushes_toward(params, push_heading_deg, "push_heading_deg")
    res, summary = run_quadruped_recover(
        params,
        duration,
        push_heading_deg=push_heading_deg,
        robot_file=robot_file,
        progress=progress,
        seed=seed,
    )
    summary["provenance"] = provenance(true, provenance_file, seed)
    return LeggedRun(params=true, summary=summary, run=res, kind="recover")


__all__ = ["LEG_LOG_FORMATS", "LeggedRun", "four_legged", "robot_model"]
