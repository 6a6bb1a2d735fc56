"""Run every benchmark of the project and write the numbers with the machine's description.

Usage: ``python benchmarks/run.py --out benchmarks/results.json``
(``--only NAME --merge``: run one benchmark and keep the others' numbers in the file).

Imports every ``benchmarks/bench_*.py``, calls its ``run() -> dict`` and records the numbers;
a bench that raises is recorded with its error and the others go on. :func:`markdown` tables
them: ``tools/render_numbers.py`` (run by ``make bench``) writes that table and the speed
numbers into docs/benchmarks.md and the README.
"""

from __future__ import annotations

import argparse
import datetime as dt
import importlib.util
import json
import os
import platform
import sys
import time
import traceback
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _memory_gib() -> float | None:
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemTotal:"):
                return round(int(line.split()[1]) / 2**20, 1)
    except OSError:
        pass
    return None


def _version(module: str) -> str | None:
    try:
        return str(importlib.import_module(module).__version__)
    except Exception:
        return None


def machine() -> dict[str, Any]:
    return {
        "cpu_model": _cpu_model(),
        "cores": os.cpu_count(),
        "cores_usable": len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count(),
        "memory_gib": _memory_gib(),
        "os": platform.platform(),
        "python": platform.python_version(),
        "numpy": _version("numpy"),
        "mujoco": _version("mujoco"),
        "date": dt.datetime.now(dt.UTC).isoformat(timespec="seconds"),
    }


def run_benches(pattern: str = "bench_*.py") -> dict[str, Any]:
    results: dict[str, Any] = {}
    for path in sorted(HERE.glob(pattern)):
        name = path.stem.removeprefix("bench_")
        start = time.perf_counter()
        try:
            spec = importlib.util.spec_from_file_location(f"benchmarks.{path.stem}", path)
            assert spec is not None and spec.loader is not None
            module = importlib.util.module_from_spec(spec)
            spec.loader.exec_module(module)
            numbers = module.run()
            if not isinstance(numbers, dict):
                raise TypeError(f"run() returned {type(numbers).__name__}, not a dict")
            results[name] = {"ok": True, **numbers}
        except Exception as err:
            results[name] = {
                "ok": False,
                "error": f"{type(err).__name__}: {err}",
                "traceback": traceback.format_exc(),
            }
        results[name]["bench_wall_time_s"] = round(time.perf_counter() - start, 3)
    return results


def _flat(prefix: str, obj: Any) -> list[tuple[str, Any]]:
    if isinstance(obj, dict):
        out: list[tuple[str, Any]] = []
        for k, v in obj.items():
            if k in ("traceback", "ok"):
                continue
            out.extend(_flat(f"{prefix}.{k}" if prefix else str(k), v))
        return out
    return [(prefix, obj)]


def markdown(doc: dict[str, Any]) -> str:
    m = doc["machine"]
    by_bench = doc.get("machine_by_benchmark", {})
    if by_bench:  # a merged file: say when each benchmark ran
        m = {**m, "date": ", ".join(f"{name} {mb['date']}" for name, mb in by_bench.items())}
        m.update({k: v for k, v in next(iter(by_bench.values())).items() if k != "date"})
    lines = [
        f"Measured {m['date']} on {m['cpu_model']} ({m['cores']} cores, {m['memory_gib']} GiB), "
        f"Python {m['python']}, numpy {m['numpy']}, mujoco {m['mujoco']} (`make bench`).",
        "",
        "| benchmark | value |",
        "|---|---|",
    ]
    for name, numbers in doc["benchmarks"].items():
        if not numbers.get("ok"):
            lines.append(f"| {name} | failed: {numbers.get('error', '?')} |")
            continue
        for key, value in _flat(name, numbers):
            if key.endswith("method") or key.endswith("bench_wall_time_s"):
                continue
            text = f"{value:.4g}" if isinstance(value, float) else str(value)
            lines.append(f"| {key} | {text} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=HERE / "results.json")
    parser.add_argument("--only", default="*", help="run only bench_<ONLY>.py (a glob)")
    parser.add_argument(
        "--merge",
        action="store_true",
        help="keep the other benchmarks of an existing --out file (the machine of those run now goes "
        "to machine_by_benchmark)",
    )
    args = parser.parse_args(argv)
    sys.path.insert(0, str(HERE))
    results = run_benches(f"bench_{args.only}.py")
    doc: dict[str, Any] = {"machine": machine(), "benchmarks": results}
    if args.merge and args.out.exists():
        old = json.loads(args.out.read_text(encoding="utf-8"))
        now = doc["machine"]
        doc = {**old, "benchmarks": {**old.get("benchmarks", {}), **results}}
        doc["machine_by_benchmark"] = {**old.get("machine_by_benchmark", {}), **dict.fromkeys(results, now)}
    for key, value in _flat("", doc["benchmarks"]):
        print(f"{key}: {value}")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    tmp = args.out.with_name(f".{args.out.name}.tmp")
    tmp.write_text(json.dumps(doc, indent=2) + "\n", encoding="utf-8")
    os.replace(tmp, args.out)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
