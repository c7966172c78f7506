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
# # Learning curves: Table 4 and Fig. 11
#
# From a run directory's per-period statistics (SPEC §10), through `khepera_emo.analysis.report`:
#
# - **Table 4**: per controller, the mean over trials of each trial's mean over the last half of its periods,
#   with a 95 % confidence interval over trials (Student's t), beside the paper's numbers;
# - **Fig. 11**: each statistic per period, mean over trials with 95 % error bars, one line per controller;
# - the paper's claims, each stated from our numbers.
#
# Inputs (environment variables): `KHEPERA_RUN`, an experiment directory (`khepera-emo experiment`) or a
# trial directory (`khepera-emo trial --out DIR`), default `runs/quick` (what `make run` writes);
# `KHEPERA_FIGURES`, where the figure goes (default `notebooks/figures/`).

# %%
import os
import pathlib

import khepera_emo
from khepera_emo.analysis import report
from khepera_emo.analysis.show import show
from khepera_emo.runs import experiment

ROOT = pathlib.Path(khepera_emo.__file__).resolve().parent.parent
RUN = pathlib.Path(os.environ.get("KHEPERA_RUN", ROOT / "runs" / "quick"))
FIGURES = pathlib.Path(os.environ.get("KHEPERA_FIGURES", ROOT / "notebooks" / "figures"))
FIGURES.mkdir(parents=True, exist_ok=True)

# %%
periods = experiment.load_periods(RUN)
controllers = list(dict.fromkeys(periods["controller"]))
print(
    f"{RUN}: controllers {controllers}, {periods['trial'].nunique()} trial(s) each, {periods['period'].max()} periods"
)

# %% [markdown]
# ## Table 4: last-half means, ours beside the paper's

# %%
table = report.table4(periods)
show(report.table4_markdown(table))

# %% [markdown]
# ## The paper's claims, from our numbers

# %%
show("\n".join(f"- {line}" for line in report.verdicts(periods)))

# %% [markdown]
# ## Fig. 11: each statistic per period, 95 % error bars over trials

# %%
figure = FIGURES / "fig11_learning_curves.png"
report.figure11(periods, figure)
show(figure)
