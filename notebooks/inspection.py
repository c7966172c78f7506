# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # What the robot learned, and why
#
# `khepera_emo.analysis.inspection` (the `khepera-emo inspect` command) runs robots with a run's trained networks —
# learning on, as in the run — and, beside them, the scripted oracle of SPEC §2 at the same triggers. At every trigger
# it notes the situation the robot was in (privileged world state, for analysis only: a window it can smell, hungry
# with a lamp in sight, hungry in the dark, fed), what it chose, how far apart its Q-values were and why it was
# triggered. Here: the two situation tables side by side, the Monte Carlo returns by (situation, behaviour), the
# trace of the steps after a window opens, and the networks' Q over hunger × warmth.
#
# Inputs (environment variables): `KHEPERA_RUN`, an experiment or trial directory (default `results/paper`);
# `KHEPERA_INSPECT_STEPS` and `KHEPERA_INSPECT_ROBOTS`, the scale (default 10,000 steps × 8 robots);
# `KHEPERA_FIGURES`, where the figures go (default `notebooks/figures/`).

# %%
import os
import pathlib

import khepera_emo
from khepera_emo.analysis import inspection
from khepera_emo.analysis.show import show

ROOT = pathlib.Path(khepera_emo.__file__).resolve().parent.parent
RUN = pathlib.Path(os.environ.get("KHEPERA_RUN", ROOT / "results" / "paper"))
STEPS = int(os.environ.get("KHEPERA_INSPECT_STEPS", "10000"))
ROBOTS = int(os.environ.get("KHEPERA_INSPECT_ROBOTS", "8"))
FIGURES = pathlib.Path(os.environ.get("KHEPERA_FIGURES", ROOT / "notebooks" / "figures"))
FIGURES.mkdir(parents=True, exist_ok=True)
if not (RUN / "networks.npz").is_file():
    raise FileNotFoundError(f"{RUN} does not exist or holds no networks.npz: set KHEPERA_RUN to a run directory")

# %% [markdown]
# ## The learner and the oracle, at the same scale and seed

# %%
learner = inspection.inspect_run(RUN, robots=ROBOTS, steps=STEPS, seed=77)
oracle = inspection.inspect_run("oracle", robots=ROBOTS, steps=STEPS, seed=77)
columns = ["situation", "triggers", "p_avoid_obstacles", "p_seek_light", "p_wall_following", "q_spread", "run_length"]
for result in (learner, oracle):
    show(f"**{result.source}**: mean E {result.energy:.3f}, {result.deaths} deaths")
    show(inspection.situation_table(result)[[*columns, "oracle_pick", "agrees_with_oracle"]].round(3))

# %% [markdown]
# ## Returns by (situation, behaviour) under each policy
# What a choice is worth depends on the policy that follows it: under the oracle, the oracle's pick is usually
# the best; under a policy that chooses at random, leaving can be worth more than staying.

# %%
for result in (learner, oracle):
    show(f"**{result.source}**")
    show(inspection.return_table(result).round(3))

# %% [markdown]
# ## After a window opens, and the learner's Q over hunger × warmth

# %%
for name, result in (("learner", learner), ("oracle", oracle)):
    inspection.write_inspection(result, FIGURES / f"inspect-{name}")
show(FIGURES / "inspect-oracle" / "inspect_window.png")
show(FIGURES / "inspect-learner" / "inspect_q.png")
