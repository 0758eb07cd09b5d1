"""Gymnasium environments on the vector of plants (docs/learning.md); needs the ``gym`` extra.

``StewartEnv`` is one plant as a ``gymnasium.Env``; ``StewartVectorEnv`` is N plants as a native
``gymnasium.vector.VectorEnv`` stepped in one call of the core (``stewart.TaskVector``), with the
observation and the reward computed in Rust and the next-step autoreset. Both take the same
keyword arguments and pickle as those arguments, so they work under process-based wrappers
(``gymnasium.vector.AsyncVectorEnv`` with ``context="spawn"``).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from stewart._core import DEFAULT_CONTROL_RATE, Controller, Platform, Sensors, TaskVector

__all__ = [
    "ACTION_UNITS",
    "OBSERVATION_BOUND",
    "OBSERVATION_UNITS",
    "TASKS",
    "StewartEnv",
    "StewartVectorEnv",
    "pd_plus",
]

#: The tasks: their reference (docs/learning.md, "Tasks").
TASKS = ("track_case2", "track_random", "set_point")

#: What each observation entry is, with its unit: four blocks of six legs.
OBSERVATION_UNITS = tuple(
    f"{name}[{leg}] ({unit})"
    for name, unit in (
        ("q - q_d", "m"),
        ("qd - qd_d", "m/s"),
        ("q_d - q_home", "m"),
        ("qd_d", "m/s"),
    )
    for leg in range(1, 7)
)

#: The action: a leg force per leg in units of ``action_scale`` newtons, clipped to [-1, 1].
ACTION_UNITS = tuple(f"u[{leg}] (action_scale N)" for leg in range(1, 7))

_OBS = len(OBSERVATION_UNITS)


def pd_plus(kp: float = 4000.0, kd: float = 150.0) -> Controller:
    """The PD+ law the residual tasks add the action to (Case 2's gains by default)."""
    return Controller.pd_plus(kp=kp, kd=kd)


def _seeds(rng: np.random.Generator, n: int) -> list[int]:
    return [int(s) for s in rng.integers(0, 2**63, size=n, dtype=np.int64)]


def _check_seed(seed: object) -> None:
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, (int, np.integer))):
        from stewart.errors import InputError

        raise InputError(f"invalid `seed`: {seed!r}; expected an integer or None")


class _Task:
    """The keyword arguments both environments take, and the TaskVector they build."""

    def __init__(
        self,
        n: int,
        task: str = "track_case2",
        *,
        platform: Platform | None = None,
        controller: Controller | None | str = "pd_plus",
        reference: dict[str, Any] | None = None,
        randomization: dict[str, Any] | None = None,
        reward: dict[str, float] | None = None,
        action_scale: float | list[float] = 50.0,
        horizon: int = 1000,
        control_rate: float = DEFAULT_CONTROL_RATE,
        sensors: Sensors | None = None,
        threads: int = 0,
    ) -> None:
        # The TaskVector's own arguments, passed on as they are.
        passed: dict[str, Any] = dict(
            task=task,
            reference=reference,
            randomization=randomization,
            reward=reward,
            action_scale=action_scale,
            horizon=horizon,
            control_rate=control_rate,
            sensors=sensors,
            threads=threads,
        )
        #: What rebuilds these environments (pickles and process-based wrappers).
        self.kwargs: dict[str, Any] = dict(passed, platform=platform, controller=controller)
        law = pd_plus() if controller == "pd_plus" else controller
        if isinstance(law, str):
            from stewart.errors import InputError

            raise InputError(
                f"invalid `controller`: {law!r}; expected a Controller, 'pd_plus' or None"
            )
        self.vector = TaskVector(
            platform if platform is not None else Platform.default().with_ideal_actuators(),
            n,
            controller=law,
            **passed,
        )


#: The observation's bounds: 1 m for the length blocks (more than any stroke), 100 m/s for
#: the rate blocks.
OBSERVATION_BOUND = np.repeat([1.0, 100.0, 1.0, 100.0], 6)


def _spaces() -> tuple[spaces.Box, spaces.Box]:
    obs = spaces.Box(-OBSERVATION_BOUND, OBSERVATION_BOUND, dtype=np.float64)
    act = spaces.Box(-1.0, 1.0, shape=(6,), dtype=np.float64)
    return obs, act


class StewartVectorEnv(VectorEnv):
    """``num_envs`` plants as one vector environment, stepped in one call of the core.

    Observations ``(num_envs, 24)`` and rewards are the core's arrays, overwritten in place at
    the next step (copy them to keep them). Autoreset is ``NEXT_STEP``: the step after an
    episode ends starts the next one for that plant (its action ignored, reward 0).
    """

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(self, num_envs: int = 16, task: str = "track_case2", **kwargs: Any) -> None:
        self._task = _Task(num_envs, task, **kwargs)
        self._core = self._task.vector
        self.num_envs = num_envs
        self.single_observation_space, self.single_action_space = _spaces()
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self.render_mode = None
        self._info: dict[str, Any] = {}
        self._obs = self._core.observation
        self._reward = self._core.reward
        self._terminated = self._core.terminated
        self._truncated = self._core.truncated

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Starts every plant's episode; plant ``i``'s draws come from a stream the seed fixes."""
        _check_seed(seed)
        if seed is not None:
            self._np_random, self._np_random_seed = gym.utils.seeding.np_random(seed)
        self._core.reset(_seeds(self.np_random, self.num_envs))
        return self._obs, {}

    def step(
        self, actions: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """One control period of every plant (actions ``(num_envs, 6)``, clipped to [-1, 1])."""
        a = np.ascontiguousarray(actions, dtype=np.float64)
        self._core.step(a)
        return self._obs, self._reward, self._terminated, self._truncated, self._info

    def __getstate__(self) -> dict[str, Any]:
        return {"num_envs": self.num_envs, "kwargs": self._task.kwargs}

    def __setstate__(self, state: dict[str, Any]) -> None:
        kwargs = dict(state["kwargs"])
        task = kwargs.pop("task")
        self.__init__(state["num_envs"], task, **kwargs)  # type: ignore[misc]


class StewartEnv(gym.Env):
    """One plant as a ``gymnasium.Env`` (the same tasks and arguments as the vector)."""

    metadata = {"render_modes": []}

    def __init__(self, task: str = "track_case2", **kwargs: Any) -> None:
        kwargs.setdefault("threads", 1)
        self._task = _Task(1, task, **kwargs)
        self._core = self._task.vector
        self.observation_space, self.action_space = _spaces()

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Starts an episode; its draws come from a stream the seed fixes."""
        _check_seed(seed)
        super().reset(seed=seed)
        self._core.reset(_seeds(self.np_random, 1))
        return self._core.observation[0].copy(), {}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """One control period under ``action`` ``(6,)`` (clipped to [-1, 1])."""
        a = np.ascontiguousarray(np.reshape(action, (1, 6)), dtype=np.float64)
        self._core.step(a)
        info: dict[str, Any] = {}
        if self._core.terminated[0]:
            info["reason"] = self._core.reason(0)
        return (
            self._core.observation[0].copy(),
            float(self._core.reward[0]),
            bool(self._core.terminated[0]),
            bool(self._core.truncated[0]),
            info,
        )

    def __getstate__(self) -> dict[str, Any]:
        return {"kwargs": self._task.kwargs}

    def __setstate__(self, state: dict[str, Any]) -> None:
        kwargs = dict(state["kwargs"])
        task = kwargs.pop("task")
        self.__init__(task, **kwargs)  # type: ignore[misc]
