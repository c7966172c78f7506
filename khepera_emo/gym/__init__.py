"""Gymnasium environments over the Khepera world: the survival task and the paper's decision problem.

Importing this module registers two ids with gymnasium (1.x), so that from a fresh interpreter

    env = gymnasium.make("khepera_emo.gym:khepera-emo/Survival-v0")
    env = gymnasium.make("khepera_emo.gym:khepera-emo/Coordinate-v0", perception="sensations")

work (gymnasium imports the module named before the colon). It needs the optional extra `gym`
(`pip install "khepera-emo[gym]"`: gymnasium, shimmy, stable-baselines3); the rest of the package does not.

- `khepera-emo/Survival-v0` (`SurvivalEnv`): the composer door (`task.make_env`) through shimmy. Action: the two
  wheel speeds, `Box(-1, 1, (2,))`; observation: a `Dict` of make_env's observations with their bounds; reward:
  R_s (Eq. 14); terminated when energy reaches 0. `reset(seed=k)` reseeds the composer environment's
  random_state, from which the task draws the episode's world stream (SPEC §2), so it reproduces the episode.
  `SurvivalVectorEnv` is the same task for N robots in one `BatchedWorld` (also `gymnasium.make_vec(...,
  vectorization_mode="vector_entry_point")`).
- `khepera-emo/Coordinate-v0` (`CoordinateEnv`): the paper's decision problem as a semi-MDP. The action is a
  behaviour (`Discrete(3)`, `behaviours.BEHAVIOURS` order); the chosen behaviour drives the robot every control
  step until the next trigger of the paper's event detector (SPEC §8, on the emotion model run as the
  controllers run it), and the step returns the state there (feelings or sensations) and the reinforcement at
  that step (R_e or R_s). With the same choices at the same triggers it follows robot 0 of the batched runner
  (`trial.TrialBatch`) with the same seed step for step, so an off-the-shelf agent faces exactly the problem the
  paper's Q-learning coordinator faces.

Coordinate-v0 has no batched form: its steps last a different number of control steps for each robot, and the
batched world steps every robot on every call, so a synchronous vector of it would have to hold the robots that
have triggered while the others run, which `BatchedWorld` cannot. Vectorise it with gymnasium's `SyncVectorEnv`
or Stable-Baselines3's `DummyVecEnv`/`SubprocVecEnv` of `CoordinateEnv`s.
"""

from __future__ import annotations

try:
    import gymnasium
    import shimmy.dm_control_compatibility  # noqa: F401  (Survival-v0's door)
except ImportError as error:  # the package works without the extra; this subpackage does not
    raise ImportError(
        f'khepera_emo.gym needs the optional extra "gym" ({error.name} is missing): pip install "khepera-emo[gym]"'
    ) from error

from khepera_emo.config import PERCEPTIONS, REINFORCEMENTS
from khepera_emo.gym.coordinate import CoordinateEnv
from khepera_emo.gym.survival import SurvivalEnv
from khepera_emo.gym.vector import SurvivalVectorEnv

__all__ = [
    "COORDINATE_ID",
    "PERCEPTIONS",
    "REINFORCEMENTS",
    "SURVIVAL_ID",
    "CoordinateEnv",
    "SurvivalEnv",
    "SurvivalVectorEnv",
]

SURVIVAL_ID = "khepera-emo/Survival-v0"
COORDINATE_ID = "khepera-emo/Coordinate-v0"


def _register() -> None:
    """Registers both ids (once: a second import, e.g. a reload, leaves the registry as it is)."""
    if SURVIVAL_ID not in gymnasium.registry:
        gymnasium.register(
            id=SURVIVAL_ID,
            entry_point=f"{__name__}.survival:SurvivalEnv",
            vector_entry_point=f"{__name__}.vector:SurvivalVectorEnv",
        )
    if COORDINATE_ID not in gymnasium.registry:
        gymnasium.register(id=COORDINATE_ID, entry_point=f"{__name__}.coordinate:CoordinateEnv")


_register()
