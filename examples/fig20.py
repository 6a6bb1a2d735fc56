# %% [markdown]
# # Fig 20 of Cely et al. (2019), step by step
#
# The walking experiment of Section 3.1 on the MuJoCo twin: plan the footsteps, walk 54 s in
# closed loop, read the log with pandas and draw the CoM, the Uzmp and the feet (Fig 20).
# Run it as a script (`python examples/fig20.py [DURATION_S]`, it writes `fig20.png` in the
# current folder) or cell by cell in an editor that knows `# %%` cells (VS Code, Jupyter).

# %%
import sys

import pandas as pd

from aquawalk.experiments.plots import plot_com_feet
from aquawalk.experiments.walk import run_walk, walking_gait
from aquawalk.figures import save_figure
from aquawalk.params import load_params

duration_s = float(sys.argv[1]) if len(sys.argv) > 1 else 54.0  # the paper's walk lasts 54 s
params = load_params()  # the paper's Table 2; load_params("examples/robot_heavy.toml") for another robot

# %% [markdown]
# The footstep plan: swings of `[gait] step_length` each, as many as fit in the duration.

# %%
gait = walking_gait(params, duration_s, None)
print(f"{len(gait.steps)} swings of {params.gait.step_length} m planned over {duration_s:g} s")

# %% [markdown]
# The closed loop: the MPC plans the CoM from the Uzmp reference, the controller tracks it
# through inverse dynamics and the contact-force QP, the twin answers.

# %%
result = run_walk(params, duration_s=duration_s)
summary = result.to_json_dict()
print(
    f"fell: {summary['fell']}; {summary['steps_taken']} steps, {summary['distance_m']:.3f} m, "
    f"{summary['mean_speed_mps']:.4f} m/s (the paper: about 0.02 m/s)"
)

# %% [markdown]
# The log as a pandas frame (columns in docs/logs.md): how far the measured Uzmp strays from its
# reference, and how often it is inside the feet's support.

# %%
log = result.run.log.to_frame()
error_mm = 1000 * (log["uzmp_true"] - log["uzmp_ref"]).abs()
inside = (log["uzmp_true"] >= log["support_true_lower"]) & (log["uzmp_true"] <= log["support_true_upper"])
print(f"Uzmp error: median {error_mm.median():.1f} mm, 95th percentile {error_mm.quantile(0.95):.1f} mm")
print(f"Uzmp inside the support: {100 * inside.mean():.0f} % of the rows")
print(pd.DataFrame({"x": log["x"], "uzmp_true": log["uzmp_true"]}).describe().loc[["min", "max"]])

# %% [markdown]
# Fig 20: the CoM, its plan, the Uzmp and its reference over the support region; the feet.

# %%
fig = plot_com_feet(result.run.log, f"Walking {duration_s:g} s: CoM, Uzmp and feet (content of Fig 20)")
print(f"figure: {save_figure(fig, 'fig20.png')}")
fig  # noqa: B018  (in a notebook the figure shows here)
