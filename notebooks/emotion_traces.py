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
# # Emotion traces
#
# Two views of the emotion model (SPEC §4, Gadanho & Hallam 2001 §2.2):
#
# 1. **Fig. 2** of the paper, reproduced from `khepera_emo.emotion.EmotionModel`: one emotion with a
#    dependency of 0.8 on one feeling, its sensation on for 400 steps and then off. The emotion sits at 0.8
#    while the sensation is on, drops at once when it goes off, stays active for hundreds of steps on its
#    hormone, and decays to near 0 by step 2000.
# 2. **A recorded run** (`khepera-emo record --out runs/run.mcap`): the robot's sensations, feelings, hormones
#    and emotion intensities over time, with the dominant emotion as coloured bands and the controller's
#    trigger events as ticks.
#
# Inputs (environment variables): `KHEPERA_LOG`, the MCAP log (default `runs/run.mcap` under the repository);
# `KHEPERA_FIGURES`, where the figures go (default `notebooks/figures/`).

# %%
import os
import pathlib

import matplotlib.pyplot as plt
import numpy as np

import khepera_emo
from khepera_emo import config as config_lib
from khepera_emo.analysis.show import show
from khepera_emo.config import EMOTION_NAMES, FEELING_NAMES
from khepera_emo.emotion import EmotionModel
from khepera_emo.media import log_reader, scene

ROOT = pathlib.Path(khepera_emo.__file__).resolve().parent.parent
LOG = pathlib.Path(os.environ.get("KHEPERA_LOG", ROOT / "runs" / "run.mcap"))
FIGURES = pathlib.Path(os.environ.get("KHEPERA_FIGURES", ROOT / "notebooks" / "figures"))
FIGURES.mkdir(parents=True, exist_ok=True)

# %% [markdown]
# ## Fig. 2: an emotion's response to a sensation

# %%
model = EmotionModel(dependencies=[[0.8]], bias=[0.0])
ON, TOTAL = 400, 2000
steps = np.arange(1, TOTAL + 1)
sensation = (steps <= ON).astype(float)
states = [model.step([s]) for s in sensation]
trace = {
    "sensation": sensation,
    "feeling": np.array([s.feelings[0] for s in states]),
    "hormone": np.array([s.hormones[0] for s in states]),
    "emotion": np.array([s.intensities[0] for s in states]),
}

fig, ax = plt.subplots(figsize=(8, 3.5))
for name, values in trace.items():
    ax.plot(steps, values, label=name, lw=2 if name == "emotion" else 1)
ax.axhline(model.config.ith_a, color="grey", ls=":", lw=1, label="activation threshold")
ax.set(xlabel="step", ylabel="intensity", ylim=(-0.02, 1.05), title="Fig. 2: emotional response to a sensation")
ax.legend(loc="upper right")
fig.tight_layout()
fig.savefig(FIGURES / "fig2_emotion_response.png", dpi=120)
print(
    f"emotion at step {ON}: {trace['emotion'][ON - 1]:.3f}, at step {ON + 1}: {trace['emotion'][ON]:.3f}, "
    f"at step {TOTAL}: {trace['emotion'][-1]:.4f}"
)

# %% [markdown]
# ## A recorded run
#
# `read_recording` gives the run as arrays (and `.frame()` as a DataFrame). A truncated log (its writer was
# stopped mid-run) reads its complete steps, with a warning.

# %%
if not LOG.is_file():
    raise FileNotFoundError(f"{LOG} does not exist: run `khepera-emo record --out {LOG}` or set KHEPERA_LOG")
run = log_reader.read_recording(LOG)
settings = run.metadata["settings"]
print(
    f"{LOG.name}: {settings['controller']}, seed {settings['seed']}, {len(run)} steps "
    f"({run.time[-1]:.0f} s simulated), {len(run.triggers)} triggers, git {run.metadata.get('git_commit')}"
)
show(run.frame().describe().T.round(3))


# %%
def dominant_bands(ax, time, dominant):
    """Shades the axis by the dominant emotion of each step (neutral left unshaded)."""
    for index, name in enumerate(config_lib.DOMINANT_NAMES[:-1]):
        ax.fill_between(
            time,
            0,
            1,
            where=dominant == index,
            step="post",
            color=scene.DOMINANT_COLOURS[name],
            alpha=0.18,
            lw=0,
            transform=ax.get_xaxis_transform(),
        )


groups = [
    ("sensations", run.sensations, FEELING_NAMES),
    ("feelings", run.feelings, FEELING_NAMES),
    ("hormones", run.hormones, FEELING_NAMES),
    ("emotion intensities", run.intensities, EMOTION_NAMES),
]
fig, axes = plt.subplots(len(groups), 1, figsize=(11, 10), sharex=True)
for ax, (title, values, names) in zip(axes, groups, strict=True):
    dominant_bands(ax, run.time, run.dominant)
    for i, name in enumerate(names):
        colour = scene.DOMINANT_COLOURS.get(name)  # emotions in their colours
        ax.plot(run.time, values[:, i], lw=0.8, label=name, color=colour)
    ax.vlines(run.triggers["time"], 0.94, 1.0, transform=ax.get_xaxis_transform(), color="black", lw=0.6)
    ax.set_ylabel(title)
    ax.legend(loc="center left", bbox_to_anchor=(1.0, 0.5), fontsize=8)
axes[0].set_title("bands: dominant emotion (green happiness, blue sadness, purple fear, red anger); ticks: triggers")
axes[-1].set_xlabel("simulated time, s")
fig.tight_layout()
fig.savefig(FIGURES / "emotion_traces.png", dpi=120)

# %% [markdown]
# How long each emotion dominated, and why the controller ran:

# %%
frame = run.frame()
print(frame["dominant"].value_counts(normalize=True).mul(100).round(1).rename("% of steps").to_string())
print(run.triggers["cause_name"].value_counts().rename("triggers").to_string())
