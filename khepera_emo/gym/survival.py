"""`khepera-emo/Survival-v0`: the composer door (`task.make_env`) through shimmy, with bounded spaces."""

from __future__ import annotations

from gymnasium.utils import EzPickle
from shimmy.dm_control_compatibility import DmControlCompatibilityV0

from khepera_emo import task as task_lib
from khepera_emo.gym.common import survival_observation_space


class SurvivalEnv(DmControlCompatibilityV0):
    """`khepera-emo/Survival-v0`: the composer door (`task.make_env`) through shimmy, with bounded spaces.

    Action: `Box(-1, 1, (2,))`, left and right wheel speeds (normalised). Observation: a `Dict` of
    `khepera/proximity` (8), `khepera/light` (8), `khepera/position` (2, m), `khepera/heading` (1, rad),
    `sensations` (8, SPEC §3), `energy` (1), `lamps` (3 × 2: lit, window open). Reward: R_s (Eq. 14).
    Terminated when energy reaches 0; truncated at `time_limit`.

    `reset(seed=k)` replaces the composer environment's random_state with `RandomState(k)` (shimmy), from
    which the task draws the episode's world stream (SPEC §2), so the same seed gives the same episode;
    `reset()` draws the next episode's stream from the same random_state.

    Args:
        seed: `make_env`'s seed: the first episode, unless reset with a seed, is robot 0 of
            `BatchedWorld(n, seed=seed)`.
        time_limit: seconds of simulated time per episode (50 ms a step), None for none.
        render_mode: shimmy's render modes (None, "rgb_array", ...; rendering needs a MUJOCO_GL backend).
        **overrides: `WorldConfig` fields, as for `make_env`.

    Raises:
        ValueError: as `make_env`.
    """

    def __init__(
        self, seed: int | None = None, time_limit: float | None = None, render_mode: str | None = None, **overrides
    ):
        super().__init__(task_lib.make_env(seed=seed, time_limit=time_limit, **overrides), render_mode=render_mode)
        EzPickle.__init__(self, seed, time_limit, render_mode, **overrides)
        shapes = {name: spec.shape for name, spec in self._env.observation_spec().items()}
        self.observation_space = survival_observation_space(shapes, self._env.task.core.layout)
        self._closed = False

    def close(self) -> None:
        """Frees the physics; closing again does nothing (gymnasium asks that of close; shimmy's would fail)."""
        if not self._closed:
            self._closed = True
            super().close()

    def behaviour_selected(self) -> None:
        """Tells the world a behaviour was selected (restlessness reset, SPEC §3); see `task.SurvivalTask`."""
        self._env.task.behaviour_selected()
