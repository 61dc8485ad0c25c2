"""A pure-Python implementation of aru's gridworld (scenario 1, 2-D, ``access-pl``), the
baseline of the single-environment benchmark: what a Python user would write without aru's
native core. It takes its parameters (layout, A2G models, fitted reward) from
``UavEnv.grid_parameters()`` and implements the step as ``crates/aru-uav/src/grid.rs`` does:
move, uniform position in the new cell, the exact A2G path loss to the sub-region's cluster,
min-max normalisation, sigmoid, the reward rule (``markov``: the link reward minus the step's
energy cost, plus the landing bonus at B; ``paper``: the paper's revisit penalty), termination
at B, truncation at the limit.

With ``grid.path_loss_table = false`` and the same uniforms (``draw=`` a function returning the
next uniform, e.g. ``UavEnv.aru_rng.random`` of a second environment seeded alike) its
rewards equal the native environment's; ``python/tests/test_pure_python.py`` checks it.
"""

from __future__ import annotations

import math
import random
from collections.abc import Callable
from typing import Any

import gymnasium as gym
from gymnasium import spaces

NORTH, SOUTH, EAST, WEST = 0, 1, 2, 3


class PureGridEnv(gym.Env):
    """aru's 2-D ``access-pl`` gridworld in plain Python (index observations)."""

    metadata: dict[str, Any] = {"render_modes": []}

    def __init__(self, params: dict[str, Any], draw: Callable[[], float] | None = None) -> None:
        self.p = params
        self.nx, self.ny = params["cells"]
        self.cell_x, self.cell_y = params["cell_m"]
        self.half_x, self.half_y = params["offset_half_width_m"]
        self.h = params["altitude_m"]
        self.sub_x, self.sub_y = params["subregion_m"]
        self.snx, self.sny = params["subregions"]
        self.clusters = params["clusters_m"]
        self.models = params["access_models"]
        self.gx, self.gy = params["goal"]
        self.rule = params["reward_rule"]
        self.move_costs = params["move_costs"]
        self.bump_cost = params["bump_cost"]
        self.landing_bonus = params["landing_bonus"]
        self.max_steps = params["max_steps"]
        self.offset = params["normaliser_offset"]
        self.scale = params["normaliser_scale"]
        self.floor = params["minmax_floor"]
        if params["normalisation"] != "minmax" or params["reward_form"] != "sigmoid":
            raise ValueError("PureGridEnv implements the sigmoid over min-max only")
        if any(m["los_model"] != "corrected" for m in self.models):
            raise ValueError("PureGridEnv implements the corrected LoS model only")
        n = self.nx * self.ny
        self.observation_space = spaces.Discrete(n)
        self.action_space = spaces.Discrete(4)
        self._draw = draw
        self._random = random.Random(0)
        self.visited = [0] * n
        self.epoch = 0
        self.ix, self.iy = params["start"]
        self.steps = 0

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        if seed is not None:
            self._random.seed(seed)
        self.epoch += 1
        self.ix, self.iy = self.p["start"]
        self.steps = 0
        s = self.iy * self.nx + self.ix
        self.visited[s] = self.epoch
        return s, {}

    def _uniform(self) -> float:
        return self._draw() if self._draw is not None else self._random.random()

    def path_loss_db(self, x: float, y: float) -> float:
        sx = min(max(int(math.floor(x / self.sub_x)), 0), self.snx - 1)
        sy = min(max(int(math.floor(y / self.sub_y)), 0), self.sny - 1)
        k = sy * self.snx + sx
        c = self.clusters[k]
        m = self.models[k]
        dx, dy, dh = x - c[0], y - c[1], self.h - c[2]
        l2 = dx * dx + dy * dy
        theta = math.degrees(math.atan2(dh, math.sqrt(l2)))
        p = 1.0 / (1.0 + m["a"] * math.exp(-m["b"] * (theta - m["a"])))
        excess = p * m["eta_los_db"] + (1.0 - p) * m["eta_nlos_db"]
        return m["fspl_at_1m_db"] + 10.0 * math.log10(l2 + dh * dh) + excess

    def step(self, action: int):
        ix, iy = self.ix, self.iy
        if action == NORTH and iy + 1 < self.ny:
            iy += 1
        elif action == SOUTH and iy > 0:
            iy -= 1
        elif action == EAST and ix + 1 < self.nx:
            ix += 1
        elif action == WEST and ix > 0:
            ix -= 1
        s = iy * self.nx + ix
        u, v = self._uniform(), self._uniform()
        x = (ix + 0.5) * self.cell_x + (2.0 * u - 1.0) * self.half_x
        x = min(max(x, ix * self.cell_x), math.nextafter((ix + 1) * self.cell_x, -math.inf))
        y = (iy + 0.5) * self.cell_y + (2.0 * v - 1.0) * self.half_y
        y = min(max(y, iy * self.cell_y), math.nextafter((iy + 1) * self.cell_y, -math.inf))
        metric = self.path_loss_db(x, y)
        d_old = abs(self.ix - self.gx) + abs(self.iy - self.gy)
        d_new = abs(ix - self.gx) + abs(iy - self.gy)
        terminated = d_new == 0
        t = min(max((metric - self.offset) * self.scale, self.floor), 1.0)
        link = 1.0 / (1.0 + math.exp(-t))
        if self.rule == "markov":
            moved = (ix, iy) != (self.ix, self.iy)
            cost = self.move_costs[action] if moved else self.bump_cost
            reward = link - cost + (self.landing_bonus if terminated else 0.0)
        else:
            fresh = self.visited[s] != self.epoch
            self.visited[s] = self.epoch
            reward = link if fresh or d_new < d_old else -1.0
        self.ix, self.iy = ix, iy
        self.steps += 1
        truncated = not terminated and self.steps >= self.max_steps
        return s, reward, terminated, truncated, {"link_metric": metric}
