"""Stable-Baselines3's ``VecEnv`` over aru's native vector env (SB3 does not accept Gymnasium
vector envs).

SB3's contract differs from Gymnasium's: ``reset()`` returns observations only, seeds come from
``seed()`` before it, ``step`` returns ``(obs, rewards, dones, infos)`` with a list of per-copy
info dicts, and a copy whose episode ends is reset within the same step, its last observation in
``infos[i]["terminal_observation"]`` and ``infos[i]["TimeLimit.truncated"]`` telling truncation
from termination. :class:`AruVecEnv` does exactly what ``DummyVecEnv`` over N
:class:`aru.UavEnv` does with the same seeds (a test checks it), stepping the copies natively.

Requires ``stable-baselines3`` (``pip install "./python[sb3]"``).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np
from gymnasium import spaces
from stable_baselines3.common.vec_env.base_vec_env import (
    VecEnv,
    VecEnvIndices,
    VecEnvObs,
    VecEnvStepReturn,
)

from . import ENV_IDS, _aru
from ._info import SCENARIO_INFO, ScenarioAttributes
from ._options import SINGLE_OPTIONS, check_options, seed_copies, stream_of
from .envs import observation_space_of
from .vector import check_max_episode_steps, int_actions

__all__ = ["AruVecEnv", "make_vec_env"]


class AruVecEnv(VecEnv, ScenarioAttributes):
    """N copies of an aru scenario as a Stable-Baselines3 ``VecEnv``.

    Args:
        num_envs: the number of copies.
        scenario, config, observation: as for :class:`aru.UavEnv`.
        seed: if given, copy ``i`` is seeded with ``seed + i`` at the first ``reset()`` (as
            ``VecEnv.seed(seed)`` does).
        max_episode_steps: aru's step limit (``grid.max_steps``, the mission's budget), as
            for :class:`aru.UavEnv`; ``None`` keeps the configuration's.
        infos: ``"ended"`` (default): ``infos[i]`` holds aru's keys, ``"TimeLimit.truncated"``
            and ``"terminal_observation"`` only for a copy whose episode ended in this step (what
            SB3's algorithms and ``VecMonitor`` read), ``{}`` for the others: 5-10x faster at
            N = 1024 (BENCHMARKS.md). ``"all"``: every copy's dict, exactly as ``DummyVecEnv``
            over N :class:`aru.UavEnv` gives them.

    The scenario's attributes (``optimum()``, ``policy_expected_return()``,
    ``max_steps``, ...: every name of :data:`aru._info.SCENARIO_INFO`) are on the adapter
    itself, as on :class:`aru.UavEnv`, and through ``get_attr`` / ``env_method`` for each
    copy.

    ``infos[i]["action_mask"]`` is the legal actions of the state of that info (the last
    state of an episode that ended, as ``DummyVecEnv``'s info is); :meth:`action_masks`
    (also through ``env_method("action_masks")``, as sb3-contrib's ``MaskablePPO`` calls it)
    gives those of every copy's current state, the next observation's.
    """

    def __init__(
        self,
        num_envs: int = 1,
        scenario: str = "grid",
        config: Any = None,
        observation: str = "index",
        seed: int | None = None,
        max_episode_steps: int | None = None,
        infos: str = "ended",
    ) -> None:
        if infos not in ("ended", "all"):
            raise ValueError(f"infos = {infos!r} is not one of: 'ended', 'all'")
        self._infos = infos
        self._core = _aru.VecEnv(
            num_envs,
            scenario,
            config,
            observation,
            "same-step",
            origin=f"AruVecEnv(scenario={scenario!r})",
            max_steps=check_max_episode_steps(max_episode_steps),
        )
        self.render_mode = None
        self._entropy = np.random.default_rng()
        self._actions = np.zeros(num_envs, dtype=np.int64)
        info = self._core.info
        obs_space = observation_space_of(info)
        super().__init__(num_envs, obs_space, spaces.Discrete(info.num_actions))
        if seed is not None:
            self.seed(seed)

    # ---- SB3's VecEnv --------------------------------------------------------------------

    def reset(self) -> VecEnvObs:
        core = self._core
        # SB3's per-copy options (set_options): each may select the stream of its seed.
        options = self._options or [{}] * self.num_envs
        streams = [stream_of(check_options(o, SINGLE_OPTIONS)) for o in options]
        seed_copies(core, self._seeds, streams, self._entropy)
        obs, info = core.reset(None)
        self.reset_infos = [_info_at(info, i) for i in range(self.num_envs)]
        self._start_info = _copy_info(self.reset_infos[0])
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        # SB3 gives (n,) or, from some policies, (n, 1): refused otherwise, and floats are
        # refused, not truncated.
        a = np.asarray(actions)
        if a.ndim == 2 and a.shape == (self.num_envs, 1):
            a = a.reshape(-1)
        self._actions = int_actions(a, self.num_envs)

    def step_wait(self) -> VecEnvStepReturn:
        obs, rewards, terminated, truncated, info = self._core.step(self._actions)
        dones = info["done"]
        final = info["final_obs"]
        time_limit = truncated & ~terminated
        ended = np.flatnonzero(dones)
        if self._infos == "all":
            infos: list[dict[str, Any]] = [_info_at(info, i) for i in range(self.num_envs)]
            for i in range(self.num_envs):
                infos[i]["TimeLimit.truncated"] = bool(time_limit[i])
        else:
            # Only the copies whose episode ended carry a dict (what SB3's algorithms and
            # VecMonitor read); the others an empty one, built cheaply.
            infos = [{} for _ in range(self.num_envs)]
            for i in ended:
                infos[i] = _info_at(info, i)
                infos[i]["TimeLimit.truncated"] = bool(time_limit[i])
        for i in ended:
            infos[i]["terminal_observation"] = final[i]
            self.reset_infos[i] = _copy_info(self._start_info)
        return obs, rewards.astype(np.float32), dones, infos

    def close(self) -> None:
        pass

    def get_images(self) -> Sequence[np.ndarray | None]:
        return [None] * self.num_envs

    def action_masks(self) -> np.ndarray:
        """The legal actions of every copy's current state: ``(num_envs, num_actions)`` int8,
        1 for a legal action."""
        return self._core.action_masks()

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        """The attributes every copy shares: ``render_mode``, ``observation_space``,
        ``action_space`` and the scenario's (every name of :data:`aru._info.SCENARIO_INFO`:
        ``num_states``, ``max_steps``, ``optimum``, ...); and each copy's ``action_masks``
        (a function of no argument)."""
        if attr_name == "action_masks":
            return [lambda i=i: self.action_masks()[i] for i in self._indices(indices)]
        if attr_name in SCENARIO_INFO:
            value = getattr(self._core.info, attr_name)
        elif attr_name in ("render_mode", "observation_space", "action_space"):
            value = getattr(self, attr_name)
        else:
            known = sorted(
                {"render_mode", "observation_space", "action_space", "action_masks", *SCENARIO_INFO}
            )
            raise AttributeError(
                f"AruVecEnv copies have no attribute {attr_name!r}; known: {known}"
            )
        return [value for _ in self._indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        raise AttributeError(
            f"cannot set {attr_name!r}: AruVecEnv copies are configured through config="
        )

    def env_method(
        self, method_name: str, *method_args: Any, indices: VecEnvIndices = None, **method_kwargs: Any
    ) -> list[Any]:
        """A method of each copy: ``"action_masks"`` (its legal actions, as sb3-contrib's
        ``MaskablePPO`` calls it) or one of the scenario's (``"optimum"``,
        ``"policy_expected_return"``, ...: the callable names of
        :data:`aru._info.SCENARIO_INFO`, the same for every copy)."""
        if method_name == "action_masks" and not method_args and not method_kwargs:
            masks = self.action_masks()
            return [masks[i] for i in self._indices(indices)]
        if method_name in SCENARIO_INFO:
            f = getattr(self._core.info, method_name)
            if callable(f):
                return [f(*method_args, **method_kwargs) for _ in self._indices(indices)]
        callables = sorted(
            n for n in SCENARIO_INFO if callable(getattr(self._core.info, n))
        )
        raise AttributeError(
            f"AruVecEnv copies have no method {method_name!r}; known: "
            f"{['action_masks', *callables]}"
        )

    def env_is_wrapped(self, wrapper_class: type, indices: VecEnvIndices = None) -> list[bool]:
        return [False for _ in self._indices(indices)]

    def _indices(self, indices: VecEnvIndices) -> list[int]:
        if indices is None:
            return list(range(self.num_envs))
        if isinstance(indices, int):
            return [indices]
        assert isinstance(indices, Iterable)
        return list(indices)

    def __repr__(self) -> str:
        return (
            f"AruVecEnv(num_envs={self.num_envs}, scenario={self._core.info.scenario!r}, "
            f"observation={self._core.info.observation!r})"
        )


def make_vec_env(env_id: str, n_envs: int = 1, seed: int | None = None, **kwargs: Any) -> AruVecEnv:
    """:class:`AruVecEnv` of a registered id (``aru/UavGrid-v0``, ``aru/UavUpDown-v0``,
    ``aru/UavMission-v0``), like SB3's ``make_vec_env``; ``kwargs`` are ``config=`` and
    ``observation=``."""
    if env_id not in ENV_IDS:
        raise ValueError(f"env_id = {env_id!r} is not one of: {', '.join(ENV_IDS)}")
    return AruVecEnv(n_envs, ENV_IDS[env_id], seed=seed, **kwargs)


_KEYS = ("state", "link_metric", "flight_length_m", "flight_time_s", "energy_j")


def _info_at(info: dict[str, Any], i: int) -> dict[str, Any]:
    d = {k: info[k][i].item() for k in _KEYS}
    d["position_m"] = info["position_m"][i].copy()
    d["action_mask"] = info["action_mask"][i].copy()
    return d


def _copy_info(info: dict[str, Any]) -> dict[str, Any]:
    """A copy of a per-copy info that shares no array with it."""
    return {k: v.copy() if isinstance(v, np.ndarray) else v for k, v in info.items()}
