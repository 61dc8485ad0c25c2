"""The native vector environment :class:`UavVectorEnv`: N copies of one scenario stepped in one
call from Rust, numpy arrays in and out, with Gymnasium's default next-step autoreset.

``gymnasium.make_vec("aru/UavGrid-v0", num_envs=N, vectorization_mode="vector_entry_point")``
returns it (so do ``aru/UavUpDown-v0`` and ``aru/UavMission-v0``). Copy ``i`` is exactly a
:class:`aru.UavEnv` reset with the same seed (``reset(seed=S)`` gives copy ``i`` the seed
``S + i``, as Gymnasium's ``SyncVectorEnv`` does), so it is equal, step for step, to
``SyncVectorEnv`` over N single environments with the same seeds.
"""

from __future__ import annotations

import copy
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

from . import _aru
from ._info import SCENARIO_INFO, ScenarioAttributes
from ._options import VECTOR_OPTIONS, check_options, reset_mask, seed_copies, stream_of, vector_seeds
from .envs import observation_space_of

__all__ = ["UavVectorEnv", "INFO_KEYS"]

#: The keys of ``info`` (each with its ``_key`` mask, all true).
INFO_KEYS = (
    "state",
    "link_metric",
    "position_m",
    "flight_length_m",
    "flight_time_s",
    "energy_j",
    "action_mask",
)


class UavVectorEnv(gym.vector.VectorEnv, ScenarioAttributes):
    """N copies of an aru scenario, stepped natively.

    Args:
        num_envs: the number of copies N (1 to 2**20).
        scenario, config, observation: as for :class:`aru.UavEnv`.
        render_mode: must be ``None`` (render a single :class:`aru.UavEnv` to see a flight).

    ``reset(seed=..., options=...)``: ``seed`` an int (copy ``i`` gets ``seed + i``), a list of
    N ints or ``None`` entries, or ``None``; ``options`` may hold ``"reset_mask"`` (a bool array
    of N: reset only those copies) and ``"stream"`` (``"learning"`` or ``"evaluation"``, for the
    seeded copies). ``step(actions)`` takes N ints and returns ``(obs, rewards, terminations,
    truncations, info)``; ``info`` holds one array per key of :data:`INFO_KEYS` with its
    ``_key`` mask, ``info["action_mask"]`` the ``(num_envs, num_actions)`` int8 legal actions
    of every copy's state (all ones unless the scenario masks actions, as the mission does);
    :meth:`action_masks` returns the same. An action illegal in its copy's state raises
    ``ValueError`` before any copy moves; ``action_space.sample(mask=tuple(masks))`` draws
    legal ones. The scenario's attributes are those of :class:`aru.UavEnv` (every name of
    :data:`aru._info.SCENARIO_INFO`).
    """

    metadata: dict[str, Any] = {
        "autoreset_mode": AutoresetMode.NEXT_STEP,
        "render_modes": [],
    }

    def __init__(
        self,
        num_envs: int = 1,
        scenario: str = "grid",
        config: Any = None,
        observation: str = "index",
        render_mode: str | None = None,
        max_episode_steps: int | None = None,
    ) -> None:
        if render_mode is not None:
            raise ValueError(
                f"render_mode = {render_mode!r}: the vector env does not render; "
                "render a single aru.UavEnv (gymnasium.make) instead"
            )
        self._core = _aru.VecEnv(
            num_envs,
            scenario,
            config,
            observation,
            "next-step",
            origin=f"UavVectorEnv(scenario={scenario!r})",
            max_steps=check_max_episode_steps(max_episode_steps),
        )
        self.num_envs = int(num_envs)
        self.render_mode = None
        self._spec = None
        info = self._core.info
        self.single_observation_space = observation_space_of(info)
        self.single_action_space = spaces.Discrete(info.num_actions)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)

    @property
    def spec(self) -> Any:
        """Gymnasium's ``EnvSpec`` (set by ``gymnasium.make_vec``), its ``max_episode_steps``
        aru's own step limit (``make_vec(..., max_episode_steps=K)`` passes ``K`` here, which
        sets aru's limit, as for :class:`aru.UavEnv`)."""
        return self._spec

    @spec.setter
    def spec(self, value: Any) -> None:
        if value is not None and value.max_episode_steps != self.max_steps:
            value = copy.deepcopy(value)
            value.max_episode_steps = self.max_steps
        self._spec = value

    def reset(
        self,
        *,
        seed: int | list[int | None] | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[np.ndarray, dict[str, Any]]:
        n = self.num_envs
        if isinstance(seed, (list, tuple)):
            seeds = vector_seeds(seed, n)
            super().reset(seed=None)
        else:
            super().reset(seed=seed)  # Gymnasium's own checks first
            seeds = vector_seeds(seed, n)
        options = check_options(options, VECTOR_OPTIONS)
        stream = stream_of(options)
        mask = reset_mask(options, n)
        core = self._core
        entropy = None if any(s is not None for s in seeds) else self.np_random_seed
        seed_copies(core, seeds, [stream] * n, self.np_random, mask, entropy)
        obs, info = core.reset(mask)
        return obs, _with_masks(info, n, mask)

    def step(
        self, actions: Any
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        a = int_actions(actions, self.num_envs)
        obs, rewards, terminations, truncations, info = self._core.step(a)
        return obs, rewards, terminations, truncations, _with_masks(info, self.num_envs)

    def action_masks(self) -> np.ndarray:
        """The legal actions of every copy's current state: ``(num_envs, num_actions)`` int8,
        1 for a legal action (``info["action_mask"]`` of the last call)."""
        return self._core.action_masks()

    def close_extras(self, **kwargs: Any) -> None:
        pass

    # ---- SyncVectorEnv's attribute access --------------------------------------------------

    def get_attr(self, name: str) -> tuple[Any, ...]:
        """The attribute ``name`` of every copy, as ``SyncVectorEnv.get_attr``: the scenario's
        (every name of :data:`aru._info.SCENARIO_INFO`, the same for every copy: a method is
        returned as the method), ``render_mode``, ``observation_space`` and
        ``action_space`` (the single copy's), and ``action_masks`` (a function of no argument
        per copy)."""
        return tuple(self._attr(name, i) for i in range(self.num_envs))

    def call(self, name: str, *args: Any, **kwargs: Any) -> tuple[Any, ...]:
        """``name`` of every copy, called with the arguments if it is a method (as
        ``SyncVectorEnv.call``): ``call("optimum")``, ``call("action_masks")``, ..."""
        out = []
        for i in range(self.num_envs):
            v = self._attr(name, i)
            out.append(v(*args, **kwargs) if callable(v) else v)
        return tuple(out)

    def set_attr(self, name: str, values: Any) -> None:
        """Refused: a copy's attributes are its scenario's (set ``config=``)."""
        raise AttributeError(
            f"cannot set {name!r}: the copies are configured through config= (rebuild the env)"
        )

    def _attr(self, name: str, i: int) -> Any:
        if name in SCENARIO_INFO:
            return getattr(self._core.info, name)
        if name == "action_masks":
            return lambda: self._core.action_masks()[i]
        if name == "render_mode":
            return None
        if name == "observation_space":
            return self.single_observation_space
        if name == "action_space":
            return self.single_action_space
        known = sorted({*SCENARIO_INFO, "action_masks", "render_mode", "observation_space", "action_space"})
        raise AttributeError(f"the copies have no attribute {name!r}; known: {known}")

    # ---- Python conventions --------------------------------------------------------------

    def __repr__(self) -> str:
        name = self.spec.id if self.spec is not None else f"scenario={self.scenario!r}"
        return f"UavVectorEnv({name}, num_envs={self.num_envs}, observation={self.observation!r})"


def _with_masks(info: dict[str, Any], n: int, mask: np.ndarray | None = None) -> dict[str, Any]:
    """Gymnasium's vector info: every key with its ``_key`` mask, the copies the call
    reports on (every copy after a step; after a reset with ``reset_mask``, the copies
    reset, as ``SyncVectorEnv`` gives them)."""
    m = np.ones(n, dtype=np.bool_) if mask is None else mask.copy()
    for k in INFO_KEYS:
        info["_" + k] = m
    return info


def check_max_episode_steps(k: Any) -> int | None:
    """``max_episode_steps=``: ``None`` or an int (its range is checked by the core)."""
    if k is None:
        return None
    if isinstance(k, bool) or not isinstance(k, (int, np.integer)):
        raise TypeError(f"max_episode_steps must be an int or None, got {type(k).__name__}")
    return int(k)


def int_actions(actions: Any, n: int) -> np.ndarray:
    """``actions`` as the int64 array of ``n`` the core takes: an integer array (or a list of
    ints) of shape ``(n,)``; floats, bools and other shapes are refused (a float is not
    silently truncated)."""
    if type(actions) is np.ndarray and actions.dtype == np.int64 and actions.shape == (n,):
        return actions
    a = np.asarray(actions)
    if a.dtype == np.bool_ or not np.issubdtype(a.dtype, np.integer):
        raise TypeError(
            f"actions must be integers (one action index per copy), got dtype {a.dtype}"
        )
    if a.shape != (n,):
        raise ValueError(f"actions has shape {a.shape}; expected (num_envs,) = ({n},)")
    return a.astype(np.int64, copy=False)
