# %% [markdown]
# # The paper's balance claims on the free-standing twin
#
# Walks at 0.02, 0.05 and 0.1 m/s with each planner model (20 s each), then the paper's two pushes
# (Fig 24) with the reaction step on and off per planner model, on the free mount (and, for
# comparison, on the boom). These are the tables of docs/control.md, "The paper's claims on the free
# mount"; the sweep is examples/sweep_free_mount.toml. Run it as a script
# (`python examples/free_mount_claims.py [OUT.json]`, 5.4 min of simulated time) or cell by cell.

# %%
import json
import sys

from aquawalk.experiments.mounts import on_mount, run_push_table, run_speed_table
from aquawalk.params import load_params

params = load_params()  # the paper's Table 2, the defaults everywhere else

# %%
speeds = run_speed_table(on_mount(params, "free"))
for r in speeds:
    print(
        f"walk {r.speed_mps:4.2f} m/s {r.planner_model:13s} {r.outcome():22s} {r.distance_m:5.3f} m, "
        f"slip {1000 * r.max_foot_slip_m:5.1f} mm, Uzmp RMS {1000 * r.uzmp_rms_error_m:5.1f} mm, CoP inside "
        f"{100 * r.cop_inside_support_fraction:5.1f} %, worst margin {1000 * r.min_cop_margin_m:6.1f} mm"
    )

# %%
pushes, _results = run_push_table(params, mounts=("free", "boom"))
for r in pushes:
    steps = ", ".join(f"{s:+.3f}" for s in r.step_back_m)
    rec = ", ".join("-" if x is None else f"{x:.2f}" for x in r.recovery_times_s)
    print(
        f"{r.mount:4s} {r.planner_model:13s} reaction {'on ' if r.reaction else 'off'} {r.outcome():24s} "
        f"steps [{steps}] m, recovered at [{rec}] s, slip {1000 * r.max_foot_slip_m:5.1f} mm, "
        f"|pitch| {r.max_abs_pitch_rad:.3f}, |lean| {r.max_abs_lean_rad:.3f} rad, CoP inside "
        f"{100 * r.cop_inside_support_fraction:5.1f} %"
    )

# %%
if len(sys.argv) > 1:
    with open(sys.argv[1], "w", encoding="utf-8") as f:
        json.dump(
            {"speeds": [r.to_json_dict() for r in speeds], "pushes": [r.to_json_dict() for r in pushes]}, f
        )
