"""khepera-emo: Gadanho & Hallam (2001), Robot Learning Driven by Emotions, in MuJoCo and dm_control.

The names a user's snippet needs, whichever folder holds them (docs/architecture.md):

    from khepera_emo import make_env, BatchedWorld, run_experiment, ExperimentConfig, PRESETS, write_report

Each is imported on first use (a module-level `__getattr__`), so `import khepera_emo` — and a light module such as
`khepera_emo.config` — imports neither torch nor MuJoCo. The package's own modules import from the modules
themselves, never from here.
"""

import importlib
import os
from typing import Any

# Headless unless told otherwise: dm_control otherwise tries GLFW at import and warns without a display.
# (Our replay draws with meshcat, not with MuJoCo's renderer; set MUJOCO_GL=egl to render with MuJoCo.)
os.environ.setdefault("MUJOCO_GL", "disable")

# Public name -> the module that owns it.
_PUBLIC = {
    # configuration (the ground)
    "WorldConfig": "khepera_emo.config",
    "EmotionConfig": "khepera_emo.config",
    "ControllerConfig": "khepera_emo.config",
    "BehaviourConfig": "khepera_emo.config",
    "LEARNERS": "khepera_emo.config",
    "DEFAULT_LEARNER": "khepera_emo.config",
    "learner_config": "khepera_emo.config",
    "Setup": "khepera_emo.run_setup",
    # the world's two doors
    "make_env": "khepera_emo.task",
    "BatchedWorld": "khepera_emo.arena.world",
    "Observation": "khepera_emo.arena.world",
    # the agent
    "EmotionModel": "khepera_emo.emotion",
    "EventDetector": "khepera_emo.triggering",
    "Coordinator": "khepera_emo.controller",
    "CONTROLLERS": "khepera_emo.compared_controllers",
    "ControllerAgent": "khepera_emo.agent",
    # running it
    "TrialBatch": "khepera_emo.runs.trial",
    "run_batch": "khepera_emo.runs.trial",
    "run_trials": "khepera_emo.runs.trial",
    "ExperimentConfig": "khepera_emo.runs.experiment_config",
    "PRESETS": "khepera_emo.runs.experiment_config",
    "run_experiment": "khepera_emo.runs.experiment",
    "load_periods": "khepera_emo.runs.experiment",
    "run_sweep": "khepera_emo.runs.sweep",
    # looking at it
    "write_report": "khepera_emo.analysis.report",
    "write_sweep_report": "khepera_emo.analysis.sweep_report",
    "inspect_run": "khepera_emo.analysis.inspection",
    "record": "khepera_emo.media.recording",
    "read_recording": "khepera_emo.media.log_reader",
}

__all__ = sorted(_PUBLIC)


def __getattr__(name: str) -> Any:
    """Imports the module that owns a public name on its first use (PEP 562) and caches the name here."""
    module = _PUBLIC.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_PUBLIC))
