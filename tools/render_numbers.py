"""Write the result numbers of README.md and docs/*.md from the files that measured them.

No result number in the README or the docs below is typed by hand: each sits in a marked block
``<!-- numbers:begin NAME -->`` ... ``<!-- numbers:end -->`` whose text this script renders from

- ``docs/demo-summary.json``: the ``summary.json`` of ``make demo`` (copied there by it), and
- ``benchmarks/results.json``: what ``make bench`` measured.

Usage: ``python tools/render_numbers.py`` rewrites every block (``make demo`` and ``make bench`` run it);
``python tools/render_numbers.py --check`` changes nothing and exits 1 naming each block that differs
from its sources (the tests run it). A block whose NAME is unknown is an error.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import re
import sys
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
DEMO = ROOT / "docs" / "demo-summary.json"
BENCH = ROOT / "benchmarks" / "results.json"
#: the files whose blocks are rendered
FILES: tuple[Path, ...] = (ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md")))

BLOCK = re.compile(r"(<!-- numbers:begin (?P<name>[\w-]+) -->\n)(?P<body>.*?)(<!-- numbers:end -->)", re.S)


class Sources:
    """The two measured files, read once."""

    def __init__(self, demo: Path = DEMO, bench: Path = BENCH) -> None:
        self.demo: dict[str, Any] = json.loads(demo.read_text(encoding="utf-8"))
        self.bench: dict[str, Any] = json.loads(bench.read_text(encoding="utf-8"))

    def b(self, key: str) -> Any:
        """The benchmark number ``bench.key`` (``"sim.bare_us_per_step"``)."""
        name, _, rest = key.partition(".")
        out: Any = self.bench["benchmarks"][name]
        for part in rest.split("."):
            out = out[part]
        return out


def g(x: float, digits: int = 3) -> str:
    """``x`` with ``digits`` significant digits, a real minus sign."""
    return f"{x:.{digits}g}".replace("-", "−")


def f(x: float, decimals: int) -> str:
    return f"{x:.{decimals}f}".replace("-", "−")


def mm(x: float) -> str:
    return f"{1000 * x:.1f}".replace("-", "−")


def pct(x: float) -> str:
    return f"{100 * x:.1f} %"


def _row(rows: Iterable[dict[str, Any]], **match: Any) -> dict[str, Any]:
    for r in rows:
        if all(r.get(k) == v for k, v in match.items()):
            return r
    raise KeyError(f"no row with {match}")


def _fell(r: dict[str, Any], t_key: str = "end_s") -> str:
    return f"fell ({r['fall_reason']}) at {f(r[t_key], 1)} s" if r["fell"] else "did not fall"


def results(s: Sources) -> str:
    """The demo's main results beside the paper's."""
    d = s.demo
    w, rec, a = d["walk"], d["recover"], d["analysis"]
    free_walk = _row(d["mounts"]["walks"], mount="free")
    walk_models = {r["planner_model"]: r for r in d["ablation"] if r["experiment"] == "walk"}
    models = " / ".join(walk_models)
    rms = " / ".join(mm(r["uzmp_rms_error_m"]) for r in walk_models.values())
    pushes = []
    paper_push = (("−0.05 m (Fig 25), steps back, at 4 s"), ("−0.1 m, at 7 s"))
    for k, dist in enumerate(rec["disturbances"]):
        rec_at = "not recovered" if dist["recovered_at_s"] is None else f"at {f(dist['recovered_at_s'], 1)} s"
        pushes.append(
            f"| push {k + 1} (peak sensed {f(dist['peak_fluid_velocity_mps'], 2)} m/s), boom: Uzmp_aux, "
            f"step, recovered | {f(dist['uzmp_aux_ref_m'], 2)} m, {f(dist['step_back_m'], 2)} m step, {rec_at} "
            f"| {paper_push[k] if k < 2 else '–'} |"
        )
    free_pushes = []
    for r in d["mounts"]["pushes"]:
        if r["mount"] != "free":
            continue
        rec_t = ", ".join(
            f"push {k + 1} {'not recovered' if t is None else f'recovered at {f(t, 1)} s'}"
            for k, t in enumerate(r["recovery_times_s"])
        )
        free_pushes.append(
            f"reaction {'on' if r['reaction'] else 'off'}: {_fell(r)}" + ("" if r["fell"] else f", {rec_t}")
        )
    lines = [
        "| | twin (this repository's demo) | paper |",
        "|---|---|---|",
        f"| walk of {f(w['duration_s'], 0)} s, boom mount | held up by the boom (it cannot tip: its pitch moment "
        f"{g(w['boom_pitch_moment_rms_nm'], 2)} N·m RMS, up to {g(w['boom_pitch_moment_max_nm'], 2)} N·m); "
        f"{w['steps_taken']} steps, {f(w['distance_m'], 2)} m, stepping at {g(w['steady_stepping_speed_mps'], 3)} m/s "
        f"(steady steps); Uzmp RMS error {mm(w['uzmp_rms_error_m'])} mm | about 0.02 m/s while stepping, on the same boom |",
        f"| walk of {f(free_walk['end_s'], 0)} s, free mount | {_fell(free_walk)}, {f(free_walk['distance_m'], 2)} m; "
        f"CoP inside the soles {pct(free_walk['cop_inside_support_fraction'])} of loaded samples; "
        f"pitch within {f(1000 * free_walk['max_abs_pitch_rad'], 0)} mrad | – (the rig holds the pitch) |",
        f"| slip limit, Eq 24 | {f(a['slip_velocity_limit_mps'], 3)} m/s | 0.3 m/s (rounded) |",
        *pushes,
        f"| the paper's two pushes, free mount | {'; '.join(free_pushes)} | – (the rig held the pitch) |",
        f"| walking Uzmp RMS error (the ablation's walks, boom), planner believing {models} | {rms} mm | – |",
    ]
    return "\n".join(lines)


def eq14(s: Sources) -> str:
    """Eq 14 at the first push against Fig 25, and how high the sensor reads the pushes' peaks."""
    from aquawalk.sim.current import paper_pushes

    d = s.demo
    high = [
        f"{f(100 * (dist['peak_fluid_velocity_mps'] / true - 1), 0)} %"
        for dist, true in zip(d["recover"]["disturbances"], paper_pushes().pulse_peak_x, strict=False)
    ]
    return (
        f"Eq 14 with Table 2's constants gives {f(d['analysis']['uzmp_aux_m'], 3)} m at −0.15 m/s, not "
        f"Fig 25's −0.05 m; the sensed peaks of the two pushes read {' and '.join(high)} above the "
        "true ones (the fluid sensor in an accelerating flow)."
    )


def timing(s: Sources) -> str:
    """How long the demo and the first compile took where they were measured."""
    d = s.demo
    total = sum(d["wall_time_s"].values())
    return (
        f"`make demo` took {f(total, 0)} s of steps on the machine that made `docs/demo-summary.json` "
        f"({d['provenance']['date_utc'][:10]}; the walk {f(d['wall_time_s']['walk'], 0)} s of it, videos included). "
        f"The first run compiles the closed loop's kernels with numba: "
        f"{f(s.b('sim.run_loop_kernels_compile_s'), 0)} s in `make bench`, "
        f"{f(s.b('sim.run_loop_kernels_cache_load_s'), 1)} s to load them from the cache afterwards; "
        "`make setup` does that compile (`aquawalk compile`)."
    )


def speed(s: Sources) -> str:
    """What the benchmark numbers say about speed."""
    b = s.b
    return "\n".join(
        [
            f"- **The closed loop**: a bare `mj_step` of the twin costs {g(b('sim.bare_us_per_step'))} µs with its "
            f"water ({g(b('sim.water_us_per_step'), 2)} µs of it). The `walk` loop runs at "
            f"**{f(b('sim.closed_loop_ratio_to_bare'), 2)} of that bare loop on the boom mount and "
            f"{f(b('sim.free_closed_loop_ratio_to_bare'), 2)} on the free mount** "
            f"(`sim.closed_loop_ratio_to_bare`; {f(b('sim.closed_loop_ratio_to_bare_dry'), 2)} of the dry model's). "
            f"A 4 ms tick, boom / free: controller {f(b('sim.controller_us_per_tick'), 0)} / "
            f"{f(b('sim.free_controller_us_per_tick'), 0)} µs, simulator {f(b('sim.simulator_us_per_tick'), 0)} / "
            f"{f(b('sim.free_simulator_us_per_tick'), 0)} µs, run loop {f(b('sim.runner_us_per_tick'), 0)} / "
            f"{f(b('sim.free_runner_us_per_tick'), 0)} µs; the plain-Python tick "
            f"(`[control] compiled = false`) is {f(b('sim.controller_compiled_over_python'), 0)}× slower.",
            f"- **Sweeps**: the pendulum sweep runs {f(b('sweep.pendulum_960_cases_per_s_1_worker'), 0)} cases/s "
            f"on one worker over 960 cases. A closed-loop `recover` case costs "
            f"{f(b('sweep.recover_case_s_in_process_warm'), 2)} s warm in one process "
            f"({g(b('sweep.recover_case_s_in_process_warm_python_tick'), 2)} s with the Python tick); the bench's "
            f"recover sweep runs {g(b('sweep.recover_cases_per_s_1_worker'), 2)} cases/s on one worker, and two "
            f"workers run it {f(b('sweep.recover_speedup_2_over_1_workers'), 2)}× faster.",
            f"- **The network bridge** (the 54 s walk in real time over loopback, boom mount): controller compute "
            f"p50 {f(b('bridge.boom.realtime_compute_us_p50'), 0)} µs, p99 "
            f"{f(b('bridge.boom.realtime_compute_us_p99'), 0)} µs on a clean link, "
            f"{b('bridge.boom.realtime_late_ticks')} late ticks of {b('bridge.boom.realtime_ticks')} "
            '(docs/protocol.md, "Measured").',
            f"- **Long runs**: a walk's resident memory grows {f(b('duration.walk_rss_marginal_kib_per_sim_s_54_600s'), 0)} "
            f"KiB per simulated second from 54 to 600 s, "
            f"{f(b('duration.walk_rss_marginal_over_log_size_54_600s'), 2)}× its log; a 1200 s walk takes "
            f"{f(b('duration.walk_wall_s_1200s'), 0)} s.",
            f"- **Compile**: the closed loop's kernels compile in {f(b('sim.run_loop_kernels_compile_s'), 0)} s "
            f"in a fresh cache and load in {f(b('sim.run_loop_kernels_cache_load_s'), 1)} s from it.",
        ]
    )


def bench_table(s: Sources) -> str:
    """Every benchmark number, as ``benchmarks/run.py`` tables them."""
    spec = importlib.util.spec_from_file_location("bench_run", ROOT / "benchmarks" / "run.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    text: str = module.markdown(s.bench)
    return text


RENDERERS: dict[str, Callable[[Sources], str]] = {
    "results": results,
    "timing": timing,
    "eq14": eq14,
    "speed": speed,
    "benchmarks-table": bench_table,
}


def render(text: str, sources: Sources, where: str = "") -> str:
    """``text`` with each block's body rendered anew."""

    def one(m: re.Match[str]) -> str:
        name = m.group("name")
        if name not in RENDERERS:
            raise SystemExit(f"{where}: unknown numbers block {name!r} (known: {', '.join(RENDERERS)})")
        return f"{m.group(1)}{RENDERERS[name](sources)}\n{m.group(4)}"

    return BLOCK.sub(one, text)


def stale(files: Iterable[Path] = FILES, sources: Sources | None = None) -> list[str]:
    """``file: block`` for each block whose text differs from what its sources give."""
    src = sources if sources is not None else Sources()
    out = []
    for path in files:
        text = path.read_text(encoding="utf-8")
        fresh = render(text, src, str(path))
        if fresh != text:
            old = {m.group("name"): m.group("body") for m in BLOCK.finditer(text)}
            new = {m.group("name"): m.group("body") for m in BLOCK.finditer(fresh)}
            out += [f"{path.relative_to(ROOT)}: {n}" for n in old if old[n] != new.get(n)]
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--check", action="store_true", help="change nothing; exit 1 if a block is stale")
    args = parser.parse_args(argv)
    if args.check:
        bad = stale()
        for line in bad:
            print(f"stale numbers: {line} (run python tools/render_numbers.py)", file=sys.stderr)
        return 1 if bad else 0
    src = Sources()
    for path in FILES:
        text = path.read_text(encoding="utf-8")
        fresh = render(text, src, str(path))
        if fresh != text:
            path.write_text(fresh, encoding="utf-8")
            print(f"rewrote the numbers of {path.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
