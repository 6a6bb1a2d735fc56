"""The summary of a sweep (``summary.json``), its robustness map (``robustness.png``) and, for the
quadruped in a current, its operating envelope (``envelope.png``).

Definitions (every count over the cases of the grid):

* ``cases_done``: cases with a row (including error rows); ``cases_failed``: error rows (the case
  raised); ``cases_fell``: rows with ``fell`` true; ``cases_pending``: cases with no row yet.
* a case *succeeded* when it ran (no error), did not fall and recovered (``recovered_at_s`` not
  null); ``success_rate`` = successes / (cases_done - cases_failed), null when no case ran.
* ``max_recoverable_push_mps``: for each push duration (key: the duration in s, as text), the
  strongest push (signed peak fluid velocity, m/s) such that it and every weaker push of the grid
  succeeded in every seed and every model-error and reaction setting swept; null when even the
  weakest failed or is not done. ``max_recoverable_push_by_model`` gives the same per setting.
* scenario ``walk``: a case succeeds when it ran and did not fall (a walk does not "recover");
  ``fastest_walk_without_slide_mps``: for each ``thrust`` setting (key ``"false"``/``"true"``),
  the fastest ``walk_speed_mps`` such that it and every slower speed of the grid succeeded in
  every seed, push and other setting swept; null when even the slowest failed or is not done.
  ``walk_falls`` counts the fall reasons per thrust setting and speed; ``fastest_trunk_speed_mps``
  the highest ``trunk_speed_mps`` (the trunk's mean speed over the full steps) of a walk that did
  not fall, per thrust setting (a gait the legs do not follow walks slower than its speed);
  ``fastest_walk_by_setting`` both per combination of the other axes swept (mount, thrust, ...).
* scenario ``quadruped-current``: a case succeeds (*survives*) when it ran and did not fall;
  ``envelope``: for each ``current_heading_deg`` and ``walk_speed_mps`` of the grid, one entry
  with ``strongest_survived_mps``, the strongest current speed ``|peak_velocity_mps|`` such that
  it and every weaker speed of the grid survived in every seed (null when even the weakest did
  not: a hole below, an error row or a case not run counts as not survived), and
  ``weakest_fallen_mps``, the weakest speed at which some case fell (null when none fell). Drawn
  in ``envelope.png`` (:func:`plot_envelope`), a polar plot over the heading.
* ``rows_dropped``: the rows this invocation's resume dropped, by reason (``duplicate``: a case
  stored twice; ``foreign``: a case that is not in the sweep); ``row_files_unreadable``: the row
  files it moved aside as unreadable (truncated, not a row file, or changed on disk: their cases
  ran again). Both 0 for a new sweep.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from ..figures import new_figure, save_figure
from ..files import write_json
from .cases import Case
from .config import SweepConfig
from .store import RowStore

MODEL_AXES: tuple[str, ...] = (
    "added_mass_scale",
    "damping_scale",
    "buoyancy_scale",
    "reaction",
    "strategy",
    "planner_model",
    "mount",
    "walk_speed_mps",
    "thrust",
    "current_heading_deg",
)

_AXIS_LABELS = {
    "duration_s": "push duration (s)",
    "added_mass_scale": "believed / true added mass",
    "damping_scale": "believed / true damping",
    "buoyancy_scale": "believed / true buoyancy factor",
    "reaction": "reaction step",
    "strategy": "balance strategy",
    "planner_model": "planner model",
    "mount": "mount",
    "walk_speed_mps": "walk speed (m/s)",
    "thrust": "thrust",
    "current_heading_deg": "current heading (deg)",
}


#: scenarios whose cases succeed by not falling (nothing to recover from)
NO_RECOVERY_SCENARIOS: tuple[str, ...] = ("walk", "quadruped-current")
ENVELOPE_SCENARIO = "quadruped-current"


def success_mask(rows: pd.DataFrame) -> pd.Series:
    """True for the rows that ran, did not fall and recovered (a walk or a quadruped in a current:
    ran and did not fall)."""
    walk = rows["scenario"].isin(NO_RECOVERY_SCENARIOS) if "scenario" in rows else False
    ok = rows["error"].isna() & (rows["fell"] == False) & (rows["recovered_at_s"].notna() | walk)  # noqa: E712
    return ok.astype(bool)


def _fastest_walks(
    cases: Sequence[Case], ok_by_id: dict[str, bool], rows: pd.DataFrame, config: SweepConfig
) -> tuple[dict[str, float | None], dict[str, dict[str, dict[str, int]]]]:
    """``fastest_walk_without_slide_mps`` and ``walk_falls`` of the summary (module docstring)."""
    fastest: dict[str, float | None] = {}
    falls: dict[str, dict[str, dict[str, int]]] = {}
    for thrust in config.thrust:
        key = _tick(thrust)
        best: float | None = None
        for speed in sorted(config.walk_speed_mps):
            at = [c for c in cases if c.thrust == thrust and c.walk_speed_mps == speed]
            if not at or not all(ok_by_id.get(c.case_id, False) for c in at):
                break
            best = speed
        fastest[key] = best
        sel = rows[(rows["thrust"] == thrust) & rows["fell"].fillna(False).astype(bool)]
        falls[key] = {
            f"{speed:g}": {str(r): int(n) for r, n in group["fall_reason"].value_counts().items()}
            for speed, group in sel.groupby("walk_speed_mps")
        }
    return fastest, falls


def _fastest_by_setting(
    cases: Sequence[Case], ok_by_id: dict[str, bool], rows: pd.DataFrame
) -> list[dict[str, Any]]:
    axes = [a for a in MODEL_AXES if a != "walk_speed_mps"]
    groups: dict[tuple[Any, ...], list[Case]] = {}
    for c in cases:
        groups.setdefault(tuple(getattr(c, a) for a in axes), []).append(c)
    speed_by_id = dict(zip(rows["case_id"], rows["trunk_speed_mps"], strict=True))
    out = []
    for key, group in groups.items():
        best: float | None = None
        for speed in sorted({c.walk_speed_mps for c in group}):
            if not all(ok_by_id.get(c.case_id, False) for c in group if c.walk_speed_mps == speed):
                break
            best = speed
        trunk = [
            float(speed_by_id[c.case_id])
            for c in group
            if ok_by_id.get(c.case_id, False) and pd.notna(speed_by_id.get(c.case_id))
        ]
        entry: dict[str, Any] = dict(zip(axes, key, strict=True))
        entry["fastest_walk_without_slide_mps"] = best
        entry["fastest_trunk_speed_mps"] = max(trunk) if trunk else None
        out.append(entry)
    return out


def _fastest_trunk(rows: pd.DataFrame, config: SweepConfig) -> dict[str, float | None]:
    out: dict[str, float | None] = {}
    ok = rows[success_mask(rows)]
    for thrust in config.thrust:
        speeds = ok.loc[ok["thrust"] == thrust, "trunk_speed_mps"].dropna()
        out[_tick(thrust)] = float(speeds.max()) if len(speeds) else None
    return out


def _max_recoverable(
    cases: Sequence[Case], ok_by_id: dict[str, bool], pushes: Sequence[float]
) -> float | None:
    best: float | None = None
    for push in sorted(pushes, key=abs):
        at_push = [c for c in cases if c.peak_velocity_mps == push]
        if not at_push or not all(ok_by_id.get(c.case_id, False) for c in at_push):
            break
        best = push
    return best


def envelope(rows: pd.DataFrame, config: SweepConfig, cases: Sequence[Case]) -> list[dict[str, Any]]:
    """The ``envelope`` of the summary (module docstring): one entry per heading and walk speed,
    sorted by walk speed, then heading."""
    rows = rows[rows["case_id"].isin({c.case_id for c in cases})]
    ok_by_id = dict(zip(rows["case_id"], success_mask(rows), strict=True))
    fell_by_id = dict(zip(rows["case_id"], rows["fell"].fillna(False).astype(bool), strict=True))
    speeds = sorted({abs(v) for v in config.peak_velocity_mps})
    out = []
    for walk in sorted(config.walk_speed_mps):
        for heading in sorted(config.current_heading_deg):
            at = [c for c in cases if c.walk_speed_mps == walk and c.current_heading_deg == heading]
            strongest: float | None = None
            weakest_fallen: float | None = None
            held = True
            for v in speeds:
                here = [c for c in at if abs(c.peak_velocity_mps) == v]
                held = held and bool(here) and all(ok_by_id.get(c.case_id, False) for c in here)
                if held:
                    strongest = v
                if weakest_fallen is None and any(fell_by_id.get(c.case_id, False) for c in here):
                    weakest_fallen = v
            out.append(
                {
                    "current_heading_deg": heading,
                    "walk_speed_mps": walk,
                    "strongest_survived_mps": strongest,
                    "weakest_fallen_mps": weakest_fallen,
                }
            )
    return out


def summarize(rows: pd.DataFrame, config: SweepConfig, cases: Sequence[Case]) -> dict[str, Any]:
    """The numbers of ``summary.json`` (see the module docstring)."""
    ids = {c.case_id for c in cases}
    rows = rows[rows["case_id"].isin(ids)]
    ok = success_mask(rows)
    ok_by_id = dict(zip(rows["case_id"], ok, strict=True))
    done = len(rows)
    failed = int(rows["error"].notna().sum())
    ran = done - failed
    by_duration: dict[str, float | None] = {}
    by_model: list[dict[str, Any]] = []
    for dur in config.duration_s:
        at_dur = [c for c in cases if c.duration_s == dur]
        by_duration[repr(dur)] = _max_recoverable(at_dur, ok_by_id, config.peak_velocity_mps)
        groups: dict[tuple[Any, ...], list[Case]] = {}
        for c in at_dur:
            groups.setdefault(tuple(getattr(c, a) for a in MODEL_AXES), []).append(c)
        for key, group in groups.items():
            entry: dict[str, Any] = {"duration_s": dur, **dict(zip(MODEL_AXES, key, strict=True))}
            entry["max_recoverable_push_mps"] = _max_recoverable(group, ok_by_id, config.peak_velocity_mps)
            by_model.append(entry)
    out: dict[str, Any] = {
        "scenario": config.scenario,
        "cases_total": len(cases),
        "cases_done": done,
        "cases_failed": failed,
        "cases_fell": int((rows["fell"] == True).sum()),  # noqa: E712
        "cases_pending": len(cases) - done,
        "success_rate": (float(ok.sum()) / ran) if ran > 0 else None,
        "max_recoverable_push_mps": by_duration,
        "max_recoverable_push_by_model": by_model,
        "wall_time_s_total": float(rows["wall_time_s"].sum()) if done else 0.0,
    }
    if config.scenario == "walk":
        fastest, falls = _fastest_walks(cases, ok_by_id, rows, config)
        out["fastest_walk_without_slide_mps"], out["walk_falls"] = fastest, falls
        out["fastest_trunk_speed_mps"] = _fastest_trunk(rows, config)
        out["fastest_walk_by_setting"] = _fastest_by_setting(cases, ok_by_id, rows)
    if config.scenario == ENVELOPE_SCENARIO:
        out["envelope"] = with_ceilings(envelope(rows, config, cases), config)
    return out


def with_ceilings(entries: list[dict[str, Any]], config: SweepConfig) -> list[dict[str, Any]]:
    """The envelope's entries with the standing robot's ceilings at their headings
    (:func:`aquawalk.quadruped.ceiling.current_ceilings`, ``analyze --robot quadruped
    --push-ceiling``): ``ceiling_slip_mps``, ``ceiling_tip_mps``, ``ceiling_tip_lean_mps``, and
    ``fraction_of_ceiling``, the strongest current survived over the lower of slip and tip (null
    when none was survived)."""
    from ..quadruped.ceiling import current_ceilings

    params = config.params.with_overrides(robot={"model": "quadruped"})
    headings = tuple(sorted({float(e["current_heading_deg"]) for e in entries}))
    rows = {r["heading_deg"]: r for r in current_ceilings(params, headings)["push_ceiling"]}
    out = []
    for e in entries:
        c = rows[float(e["current_heading_deg"])]
        ceiling = min(c["slip_mps"], c["tip_mps"])
        held = e["strongest_survived_mps"]
        out.append(
            {
                **e,
                "ceiling_slip_mps": c["slip_mps"],
                "ceiling_tip_mps": c["tip_mps"],
                "ceiling_tip_lean_mps": c["tip_lean_mps"],
                "fraction_of_ceiling": None if held is None else held / ceiling,
            }
        )
    return out


def _tick(value: Any) -> str:
    if isinstance(value, bool):
        return str(value).lower()
    return value if isinstance(value, str) else f"{value:g}"


def _success_grid(
    rows: pd.DataFrame, pushes: Sequence[float], axis: str, values: Sequence[Any]
) -> tuple[np.ndarray[Any, np.dtype[np.float64]], list[list[str]]]:
    frac = np.full((len(values), len(pushes)), np.nan)
    text = [["" for _ in pushes] for _ in values]
    ran = rows[rows["error"].isna()]
    ok = success_mask(ran)
    for i, v in enumerate(values):
        for j, p in enumerate(pushes):
            cell = (ran[axis] == v) & (ran["peak_velocity_mps"] == p)
            n = int(cell.sum())
            if n:
                k = int((ok & cell).sum())
                frac[i, j] = k / n
                text[i][j] = f"{k}/{n}"
    return frac, text


def plot_robustness(rows: pd.DataFrame, config: SweepConfig) -> Figure:
    """Success fraction over push size x duration, and x each model-error axis that was swept."""
    axes_to_plot = ["duration_s"] + [a for a in MODEL_AXES if len(getattr(config, a)) > 1]
    pushes = sorted(config.peak_velocity_mps, key=abs)
    n = len(axes_to_plot)
    import matplotlib

    fig = new_figure(max(6.5, 1.5 + 0.9 * len(pushes)), 0.8 + 2.8 * n)
    axs = fig.subplots(n, 1, squeeze=False)
    cmap = matplotlib.colormaps["RdYlGn"].with_extremes(bad="0.85")
    image = None
    for ax, axis in zip(axs[:, 0], axes_to_plot, strict=True):
        values = list(getattr(config, axis))
        frac, text = _success_grid(rows, pushes, axis, values)
        image = ax.imshow(
            np.ma.masked_invalid(frac), cmap=cmap, vmin=0.0, vmax=1.0, aspect="auto", origin="lower"
        )
        for i in range(len(values)):
            for j in range(len(pushes)):
                ax.text(j, i, text[i][j] or "—", ha="center", va="center", fontsize=8)
        ax.set_xticks(range(len(pushes)), [f"{p:g}" for p in pushes])
        ax.set_yticks(range(len(values)), [_tick(v) for v in values])
        ax.set_xlabel(
            "current speed |v| (m/s, toward the heading)"
            if config.scenario == ENVELOPE_SCENARIO
            else "peak fluid velocity of the push (m/s)"
        )
        ax.set_ylabel(_AXIS_LABELS[axis])
        ax.set_title(f"push × {_AXIS_LABELS[axis].split(' (')[0]}", fontsize=9)
    if image is not None:
        fig.colorbar(image, ax=axs[:, 0].tolist(), label="success fraction", shrink=0.8)
    fig.suptitle(
        f"Robustness map, scenario '{config.scenario}': cases recovered / cases run\n"
        f"({config.seeds} seed(s); each panel pools the axes it does not show)",
        fontsize=10,
    )
    return fig


def _speed_label(walk: float) -> str:
    return "standing" if walk == 0.0 else f"walking at {walk:g} m/s"


def plot_envelope(summary_envelope: Sequence[dict[str, Any]], config: SweepConfig) -> Figure:
    """The operating envelope (``envelope.png``): the strongest current survived against the heading
    it flows toward, one closed line per walk speed, on a polar plot read as a top view (the walking
    direction, +x, up; +y, the robot's left, to the left). A heading where even the weakest speed
    of the grid fell is drawn at 0 with an x; the weakest speed that fell, dashed."""
    fig = new_figure(6.8, 6.4)
    from matplotlib.projections.polar import PolarAxes

    ax = fig.add_subplot(projection="polar")
    assert isinstance(ax, PolarAxes)
    ax.set_theta_zero_location("N")
    ax.set_theta_direction(1)
    speeds = sorted({abs(v) for v in config.peak_velocity_mps})
    colors = [f"C{k}" for k in range(10)]
    for k, walk in enumerate(sorted(config.walk_speed_mps)):
        entries = sorted(
            (e for e in summary_envelope if e["walk_speed_mps"] == walk),
            key=lambda e: float(e["current_heading_deg"]) % 360.0,
        )
        if not entries:
            continue
        theta = np.radians([float(e["current_heading_deg"]) % 360.0 for e in entries])
        held = np.array([np.nan if e["strongest_survived_mps"] is None else e["strongest_survived_mps"]
                         for e in entries], dtype=float)  # fmt: skip
        fallen = np.array([np.nan if e["weakest_fallen_mps"] is None else e["weakest_fallen_mps"]
                           for e in entries], dtype=float)  # fmt: skip
        close = len(entries) > 2  # a closed line around the headings swept
        t_line = np.append(theta, theta[0]) if close else theta
        color = colors[k % len(colors)]
        r_line = np.nan_to_num(held, nan=0.0)
        ax.plot(
            t_line,
            np.append(r_line, r_line[0]) if close else r_line,
            "-o",
            color=color,
            label=f"{_speed_label(walk)}: strongest survived",
        )
        if np.any(np.isnan(held)):
            ax.plot(theta[np.isnan(held)], np.zeros(int(np.isnan(held).sum())), "x", color=color, ms=9,
                    label=f"{_speed_label(walk)}: even the weakest speed fell")  # fmt: skip
        if np.any(np.isfinite(fallen)):
            ax.plot(
                t_line,
                np.append(fallen, fallen[0]) if close else fallen,
                "--",
                color=color,
                lw=1.0,
                alpha=0.8,
                label=f"{_speed_label(walk)}: the weakest speed that fell",
            )
    top = speeds[-1] if speeds else 0.0
    ceil = sorted(
        (
            e
            for e in summary_envelope
            if "ceiling_tip_mps" in e and e["walk_speed_mps"] == min(config.walk_speed_mps)
        ),
        key=lambda e: float(e["current_heading_deg"]) % 360.0,
    )
    if len(ceil) > 2:
        theta = np.radians([float(e["current_heading_deg"]) % 360.0 for e in ceil])
        phys = np.array([min(e["ceiling_slip_mps"], e["ceiling_tip_mps"]) for e in ceil])
        lean = np.array([e["ceiling_tip_lean_mps"] for e in ceil])
        ax.plot(np.append(theta, theta[0]), np.append(phys, phys[0]), ":", color="0.3", lw=1.2,
                label="ceiling standing on four feet: slip or tip (analyze --push-ceiling)")  # fmt: skip
        ax.plot(np.append(theta, theta[0]), np.append(lean, lean[0]), "-.", color="0.5", lw=1.0,
                label="tip ceiling, Uzmp held at the support centre (the plan)")  # fmt: skip
        top = max(top, float(np.max(phys)))
    if speeds:
        ax.set_rlim(0.0, 1.08 * top)
        ax.set_rticks(speeds)
        ax.set_yticklabels([f"{v:g}" for v in speeds], fontsize=7)
    ax.set_rlabel_position(195.0)  # between the 180° and 210° spokes
    ax.set_thetagrids(range(0, 360, 30), [f"{d}°" for d in range(0, 360, 30)])
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.06), fontsize=8, ncols=1)
    walks = sorted(config.walk_speed_mps)
    what = " and ".join(dict.fromkeys("standing" if w == 0.0 else "walking" for w in walks))
    fig.suptitle(
        f"Operating envelope of the quadruped, {what}: the strongest steady current survived (m/s)\n"
        "against the heading it flows toward (0° = the walking direction +x, 90° = +y, left)\n"
        f"{config.duration_after_s:g} s runs, {config.seeds} seed(s); every weaker speed of the grid "
        "survived too",
        fontsize=9,
    )
    return fig


def write_summary(store: RowStore, config: SweepConfig, cases: Sequence[Case]) -> dict[str, Any]:
    """Write ``summary.json`` and ``robustness.png`` (and, scenario ``quadruped-current``,
    ``envelope.png``) into the store's folder; return the summary.

    The rows are the store's in memory (:meth:`RowStore.rows`): nothing is read back from disk.
    """
    rows = store.rows()
    summary = summarize(rows, config, cases)
    summary["rows_dropped"] = dict(store.dropped)
    summary["row_files_unreadable"] = store.unreadable
    write_json(store.out_dir / "summary.json", summary)
    save_figure(plot_robustness(rows, config), store.out_dir / "robustness.png")
    if "envelope" in summary:
        save_figure(plot_envelope(summary["envelope"], config), store.out_dir / "envelope.png")
    return summary
