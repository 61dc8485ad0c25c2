"""Several UAVs in one airspace as a PettingZoo ``ParallelEnv`` (docs/model.md §12).

``aru.multi.parallel_env(config=None)`` is the team of ``[multi]`` flying the mission of
``[mission]``: ``config=None`` is the shipped two-site scene (``examples/scenes/twosites.toml``),
or any ``config=`` that :class:`aru.UavEnv` takes (a TOML path, a dict of dotted keys, or
``(path, dict)``). Needs ``pettingzoo`` (``pip install aru[multi]``).

* **Agents** ``"uav_0"`` ... one per UAV; an agent leaves ``env.agents`` after the move it lands
  in (or at the budget's last move, or when a masked action ends the flight).
* **Actions**: ``Discrete`` over north, south, east, west (and hover when
  ``mission.hover``); each agent's legal ones are ``infos[agent]["action_mask"]`` (int8). Moves
  are simultaneous; a joint move that breaks the separation sends the movers back (a hover
  paying ``multi.conflict_penalty``): ``infos[agent]["conflicts"]``.
* **Observations**: ``MultiDiscrete``: the agent's own ``ix, iy`` and moves left, then every
  other UAV's ``ix, iy`` (its landing cell once landed) and whether it has landed.
* **Rewards**: every agent gets the team reward of the move (the users' metric, each user
  served by its best UAV, minus the airborne UAVs' energy and the landing terms).
* :meth:`UavTeamEnv.joint_optimum` is the exact joint optimum (backward induction over the
  joint states), refused beyond the memory limit before any work.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces

try:
    from pettingzoo import ParallelEnv
except ImportError as e:  # pragma: no cover - exercised only without pettingzoo
    raise ImportError(
        "aru.multi needs PettingZoo: pip install pettingzoo (or aru[multi])"
    ) from e

from . import _aru

__all__ = ["UavTeamEnv", "parallel_env"]


class UavTeamEnv(ParallelEnv):
    """The team of ``[multi]`` as a PettingZoo parallel environment."""

    metadata: dict[str, Any] = {
        "name": "aru_multi_v0",
        "render_modes": ["ansi", "rgb_array"],
        "is_parallelizable": True,
        "render_fps": 4,
    }

    def __init__(self, config: Any = None, render_mode: str | None = None) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode = {render_mode!r} is not one of: None, "
                + ", ".join(repr(m) for m in self.metadata["render_modes"])
            )
        self._core = _aru.MultiEnv(config)
        self.render_mode = render_mode
        n = self._core.uavs
        self.possible_agents: list[str] = [f"uav_{i}" for i in range(n)]
        self.agents: list[str] = []
        self._index = {a: i for i, a in enumerate(self.possible_agents)}
        nx, ny = self._core.shape
        t = self._core.budget
        self._nvec = np.array([nx, ny, t + 1] + [nx, ny, 2] * (n - 1), dtype=np.int64)
        self._obs_spaces = {a: spaces.MultiDiscrete(self._nvec) for a in self.possible_agents}
        self._act_spaces = {
            a: spaces.Discrete(self._core.num_actions) for a in self.possible_agents
        }

    def observation_space(self, agent: str) -> spaces.Space:
        """The agent's space (the same object every call, as PettingZoo asks)."""
        return self._obs_spaces[agent]

    def action_space(self, agent: str) -> spaces.Space:
        """The agent's space (the same object every call)."""
        return self._act_spaces[agent]

    def _obs(self, agent: str) -> np.ndarray:
        pos = self._core.positions()
        i = self._index[agent]
        ix, iy, _ = pos[i]
        out = [ix, iy, self._core.budget - self._core.steps]
        for j, (jx, jy, landed) in enumerate(pos):
            if j != i:
                out += [jx, jy, int(landed)]
        return np.array(out, dtype=np.int64)

    def _info(self, agent: str, extra: dict[str, Any] | None = None) -> dict[str, Any]:
        d: dict[str, Any] = {
            "action_mask": np.array(self._core.action_mask(self._index[agent]), dtype=np.int8)
        }
        if extra:
            d.update(extra)
        return d

    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, dict[str, Any]]]:
        """Starts a flight (the team is deterministic: ``seed`` seeds the action spaces'
        samplers only)."""
        if seed is not None:
            for k, a in enumerate(self.possible_agents):
                self._act_spaces[a].seed(seed + k)
                self._obs_spaces[a].seed(seed + k)
        self._core.reset()
        self.agents = self.possible_agents[:]
        return (
            {a: self._obs(a) for a in self.agents},
            {a: self._info(a) for a in self.agents},
        )

    def step(self, actions: dict[str, Any]) -> tuple[
        dict[str, np.ndarray],
        dict[str, float],
        dict[str, bool],
        dict[str, bool],
        dict[str, dict[str, Any]],
    ]:
        """One joint move: an action for every agent in ``env.agents`` (a missing one is
        refused with a ``ValueError``)."""
        if not self.agents:
            raise RuntimeError("step() after every agent has left: call reset()")
        joint = [0] * len(self.possible_agents)
        for a in self.agents:
            if a not in actions:
                raise ValueError(f"actions has no entry for {a!r}; every agent in env.agents acts")
            joint[self._index[a]] = int(actions[a])
        out = self._core.step(joint)
        acting = self.agents
        extra = {
            "conflicts": out["conflicts"],
            "refused": out["refused"],
            "team_metric": out["metric"],
        }
        obs = {a: self._obs(a) for a in acting}
        rewards = {a: float(out["reward"]) for a in acting}
        terminated = {
            a: bool(out["ended"] or out["landed"][self._index[a]]) for a in acting
        }
        truncated = {a: False for a in acting}
        infos = {a: self._info(a, extra) for a in acting}
        self.agents = [a for a in acting if not terminated[a]]
        return obs, rewards, terminated, truncated, infos

    def render(self) -> np.ndarray | str | None:
        """``"rgb_array"``: the map with every UAV's path so far in its own colour;
        ``"ansi"``: the grid as text."""
        if self.render_mode is None:
            raise RuntimeError(
                "render() called without a render_mode; create the environment with "
                'render_mode="rgb_array" or "ansi"'
            )
        if self.render_mode == "ansi":
            return self._core.render_ansi()
        return self._core.render_rgb()

    def close(self) -> None:
        pass

    def joint_optimum(self, max_memory_mb: int | None = None) -> dict[str, Any]:
        """The exact joint optimum: ``value``, the joint ``actions`` (one list per move, one
        action per UAV), every UAV's ``cells`` along it and the ``joint_states`` swept."""
        return self._core.joint_optimum(max_memory_mb)

    def fly(self, joint_actions: list[list[int]]) -> float:
        """The team return of a joint action sequence from the start (stopping where the
        flight ends); resets the environment."""
        self.reset()
        g = 0.0
        for acts in joint_actions:
            if not self.agents:
                break
            _, rew, _, _, _ = self.step(
                {a: acts[self._index[a]] for a in self.agents}
            )
            g += next(iter(rew.values()))
        return g

    @property
    def core(self) -> _aru.MultiEnv:
        """The native environment."""
        return self._core


def parallel_env(config: Any = None, render_mode: str | None = None) -> UavTeamEnv:
    """The team environment (PettingZoo's constructor convention)."""
    return UavTeamEnv(config=config, render_mode=render_mode)
