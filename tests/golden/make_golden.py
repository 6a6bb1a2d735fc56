"""The golden trajectories of tests/test_kernels.py: the outcome numbers of the 54 s walk on both
mounts and of the paper's two pushes on the boom, with the tolerance each is held to.

Run ``python tests/golden/make_golden.py`` to write ``trajectories.json`` anew after a change
that is meant to move them (and say in the commit by how much).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from aquawalk.control.controller import ControllerConfig
from aquawalk.experiments.recover import run_recover, with_default_pushes
from aquawalk.experiments.walk import run_walk
from aquawalk.params import Params

#: case -> (experiment, mount)
CASES: dict[str, tuple[str, str]] = {
    "walk_boom": ("walk", "boom"),
    "walk_free": ("walk", "free"),
    "pushes_boom": ("recover", "boom"),
}
#: each value's tolerance (absolute, its unit): the same code gives the same numbers to the last
#: bit; these leave room for another MuJoCo or NumPy build in the pinned ranges, and no more
TOLERANCE: dict[str, float] = {
    "distance_m": 1e-3,
    "max_foot_slip_m": 2e-4,
    "steps_taken": 0.0,
    "uzmp_rms_error_m": 5e-4,
    "final_com_x_m": 1e-3,
    "step_back_1_m": 1e-3,
    "step_back_2_m": 1e-3,
    "recovered_at_1_s": 0.02,
    "recovered_at_2_s": 0.02,
    "fell": 0.0,
}


def outcome(experiment: str, mount: str) -> dict[str, float]:
    """The case's outcome numbers (see :data:`TOLERANCE`)."""
    p = Params().with_overrides(robot={"mount": mount})
    paper = ControllerConfig(strategy="paper")  # the paper's method on both mounts
    if experiment == "walk":
        w = run_walk(p, config=paper).to_json_dict()
        keys = ("distance_m", "max_foot_slip_m", "steps_taken", "uzmp_rms_error_m", "fell")
        return {k: float(w[k]) for k in keys}
    r = run_recover(with_default_pushes(p), config=paper).to_json_dict()
    out: dict[str, Any] = {k: float(r[k]) for k in ("max_foot_slip_m", "final_com_x_m", "fell")}
    for k, d in enumerate(r["disturbances"][:2], start=1):
        out[f"step_back_{k}_m"] = float(d["step_back_m"])
        out[f"recovered_at_{k}_s"] = (
            float("nan") if d["recovered_at_s"] is None else float(d["recovered_at_s"])
        )
    return out


def main() -> None:
    data = {
        case: {"values": {k: [v, TOLERANCE[k]] for k, v in outcome(*spec).items()}}
        for case, spec in CASES.items()
    }
    (Path(__file__).parent / "trajectories.json").write_text(json.dumps(data, indent=1) + "\n")


if __name__ == "__main__":
    main()
