"""The Gymnasium environment :class:`UavEnv` (``aru/UavGrid-v0``, ``aru/UavUpDown-v0``,
``aru/UavMission-v0``).

Action masks
------------
Every ``info`` (of ``reset()`` and ``step()``) holds ``"action_mask"``: a numpy int8 array of
``num_actions``, 1 for the actions legal in the current state (the convention of Gymnasium's
toy-text environments), and :meth:`UavEnv.action_masks` returns the same (the method
sb3-contrib's ``MaskablePPO`` calls). Only the mission with ``mission.invalid_moves =
"masked"`` has illegal actions (moves off the grid or into a blocked cell); elsewhere the mask
is all ones. An illegal action is refused with a ``ValueError`` naming it and the legal ones,
before the world moves; there ``action_space`` is a :class:`LegalDiscrete`, whose ``sample()``
draws among the legal actions of the current state.

Seeding
-------
Every random number of an episode (the UAV's position in its cell after each move, the wind
slip of the up/down MDP) comes from one of aru's seeded streams, Xoshiro256++ seeded by
``aru_experiment::rng::stream_rng(seed, stream)``:

* ``reset(seed=S)`` seeds Gymnasium's ``np_random`` with ``S`` (``super().reset(seed=S)``) and
  aru's stream with ``stream_rng(S, learning)``: the stream ``aru train --seed S`` learns on.
  ``reset(seed=S, options={"stream": "evaluation"})`` takes the stream of ``aru train``'s
  greedy flight (``aru eval --seed S``) instead.
* ``reset()`` without a seed does not reseed: the next episode continues the stream, as
  ``aru train``'s next episode does (the scenarios draw nothing on reset). So the episodes after
  ``reset(seed=S)`` are, for the same actions, the episodes ``aru train`` runs on seed ``S``.
* The very first ``reset()`` without a seed seeds aru's stream from ``np_random`` (itself seeded
  from entropy by Gymnasium): random, as Gymnasium users expect, and reproducible from
  ``np_random_seed``.

``env.unwrapped.aru_rng`` draws from the same stream, for an agent that wants to reproduce aru's
Rust learners draw for draw (see ``python/examples/q_learning_numpy.py``).
"""

from __future__ import annotations

import copy
import sys
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from . import _aru
from ._info import ScenarioAttributes
from ._options import SINGLE_OPTIONS, check_options, seed_one, stream_of

__all__ = [
    "UavEnv",
    "StreamDraws",
    "LegalDiscrete",
    "observation_space",
    "observation_space_of",
    "make_max_episode_steps",
    "RESET_OPTIONS",
]

#: The keys ``reset(options=...)`` reads.
RESET_OPTIONS = SINGLE_OPTIONS


def observation_space(
    observation: str,
    num_states: int,
    feature_low: Any = None,
    feature_high: Any = None,
) -> spaces.Space:
    """The observation space of one environment: ``Discrete(num_states)`` for ``"index"``
    and ``"index-time"`` (pass the number of observations), the features as a float32 ``Box``
    for ``"features"`` and ``"features-time"`` (bounds ``feature_low`` and ``feature_high``,
    the scenario's; by default the 7 of ``aru._aru.FEATURE_LOW`` and ``FEATURE_HIGH``)."""
    if observation.startswith("features"):
        low = _aru.FEATURE_LOW if feature_low is None else feature_low
        high = _aru.FEATURE_HIGH if feature_high is None else feature_high
        return spaces.Box(
            low=np.asarray(low, dtype=np.float32),
            high=np.asarray(high, dtype=np.float32),
            dtype=np.float32,
        )
    return spaces.Discrete(num_states)


def observation_space_of(info: _aru.ScenarioInfo) -> spaces.Space:
    """:func:`observation_space` of a built scenario (its observation, number of
    observations and feature bounds)."""
    return observation_space(
        info.observation, info.num_observations, info.feature_low, info.feature_high
    )


def make_max_episode_steps() -> int | None:
    """The ``max_episode_steps=`` of the ``gymnasium.make`` call that is setting an
    environment's spec, if that is who is calling (``None`` otherwise).

    ``gymnasium.make(id, max_episode_steps=K)`` passes ``K`` only to the ``TimeLimit`` wrapper
    it stacks on the environment, never to the environment; the one call the environment sees
    before that wrapper is built is ``env.unwrapped.spec = EnvSpec(...)`` from inside
    ``make``. The spec's setter reads ``K`` from that frame (Gymnasium 1.1 to 1.4 name it
    ``max_episode_steps``; tested on the floor and the newest) so that aru's own limit
    becomes ``K`` and the wrapper, stacked at the same limit, never cuts an episode aru has
    not already truncated.
    """
    frame = sys._getframe(2)  # 0: here, 1: the spec setter, 2: who set the spec
    if (
        frame.f_globals.get("__name__") != "gymnasium.envs.registration"
        or frame.f_code.co_name != "make"
    ):
        return None
    k = frame.f_locals.get("max_episode_steps")
    if isinstance(k, bool) or not isinstance(k, int) or k < 1:
        return None
    return k


class LegalDiscrete(spaces.Discrete):
    """``Discrete(n)`` whose ``sample()`` without a mask draws among the actions legal in the
    current state of its environment (``core.action_mask()``), so that a random agent, and
    Gymnasium's and Stable-Baselines3's checkers, take only legal actions. With ``mask=`` or
    ``probability=`` it is ``Discrete.sample`` itself. It equals ``Discrete(n)``. A deep copy
    follows the copied environment (``copy.deepcopy(env)``); a pickled copy holds no
    environment and samples as ``Discrete(n)`` does."""

    def __init__(self, n: int, core: Any, seed: Any = None) -> None:
        super().__init__(n, seed=seed)
        self._core = core

    def sample(self, mask: Any = None, probability: Any = None) -> Any:
        if mask is None and probability is None and self._core is not None:
            mask = self._core.action_mask()
        return super().sample(mask=mask, probability=probability)

    def __deepcopy__(self, memo: dict[int, Any]) -> LegalDiscrete:
        new = type(self).__new__(type(self))
        memo[id(self)] = new
        for k, v in self.__dict__.items():
            setattr(new, k, copy.deepcopy(v, memo))
        return new

    def __getstate__(self) -> dict[str, Any]:
        # The environment is not pickled with its space.
        return {**self.__dict__, "_core": None}

    def __repr__(self) -> str:
        return f"LegalDiscrete({int(self.n)})"


class StreamDraws:
    """Draws from an environment's aru stream, in the forms aru's learners use."""

    __slots__ = ("_core",)

    def __init__(self, core: _aru.Env) -> None:
        self._core = core

    def random(self) -> float:
        """A uniform float in [0, 1) (rand's ``random::<f64>()``)."""
        return self._core.draw_random()

    def below(self, n: int) -> int:
        """A uniform integer in ``0..n`` (rand's ``random_range(0..n)``)."""
        return self._core.draw_below(n)


class UavEnv(gym.Env, ScenarioAttributes):
    """One aru scenario as a Gymnasium environment.

    Args:
        scenario: ``"grid"`` (scenario 1, 4 actions north/south/east/west, 6 in 3-D),
            ``"updown"`` (scenario 2, actions up/down) or ``"mission"`` (scenario 3, a flight
            with a budget of moves over ground users back to a landing cell: north, south,
            east, west, and hover with ``mission.hover``). The registered ids set it.
        config: aru's configuration, read as the command line reads it: ``None`` (the
            embedded defaults), a TOML file path, a dict of dotted keys (``{"grid.cells_x":
            20}``; nested dicts are flattened), or ``(path, dict)``. Refused with
            :class:`aru.ConfigError` (a ``ValueError``) naming the key, where it was set and
            the allowed range.
        observation: ``"index"`` (the state, ``Discrete(num_states)``; the mission's is
            ``t * cells + cell``, so it carries the moves made ``t``) or ``"features"`` (a
            float32 vector for function approximation: the cell centre's normalised x and y,
            its normalised altitude, the distance to B over the area's diagonal, the cell's
            expected link metric min-max normalised, the unit vector to the associated tower,
            and for the mission the moves left over the budget ``(T - t) / T``; names in
            ``feature_names``). Features are a function of the state.
        render_mode: ``None``, ``"rgb_array"`` (the heat map of the metric, sub-regions,
            clusters, towers, buildings and no-fly zones, A, B and the path so far; the
            mission's per-cell user metric, its cells, users, start and landing) or
            ``"ansi"`` (the grid as text, ``#`` a blocked cell).
        max_episode_steps: aru's step limit (``grid.max_steps``; the mission's budget
            ``mission.budget_moves``); ``None`` keeps the configuration's. ``gymnasium.make(id,
            max_episode_steps=K)`` sets it too.

    ``step`` returns ``(obs, reward, terminated, truncated, info)``; ``info`` carries
    ``state``, ``link_metric`` (measured at the drawn position, in ``metric_unit``; NaN after a
    reset), ``position_m``, and the episode's ``flight_length_m``, ``flight_time_s`` and
    ``energy_j`` along the cell centres (as ``aru train`` reports its flight), and
    ``action_mask`` (the legal actions of the new state, see the module docs). Episodes are
    truncated at aru's own step limit ``max_steps`` (``grid.max_steps``); the mission's flight
    is terminated at its budget ``max_steps`` (``mission.budget_moves``) or on landing, and a
    step after its end is refused (``RuntimeError``: reset it).

    The scenario's attributes (``max_steps``, ``optimum()``, ``state_features()``, ...: every
    name of :data:`aru._info.SCENARIO_INFO`) are read from the native core's
    :class:`aru._aru.ScenarioInfo`.

    The three ids in Gymnasium's layout (the full pages are ``docs/envs/ID.md``):

    **Description.** ``aru/UavGrid-v0``: a UAV flies a grid of cells from A to B, rewarded by
    the link metric drawn in each cell it enters (docs/model.md §6). ``aru/UavUpDown-v0``: it
    advances a column per step and chooses up or down, with wind slip (§7).
    ``aru/UavMission-v0``: a flight with a budget of ``T`` moves over ground users, back to a
    landing cell (§11). Each has an exact optimum, ``optimum()``.

    **Action Space.** ``Discrete(4)`` north, south, east, west (6 with up, down in 3-D), with
    ``grid.hover_action`` ``LegalDiscrete(5)`` (7) with hover and the moves that would bump
    masked; ``Discrete(2)`` up, down; the mission's ``LegalDiscrete(5)`` with hover, its illegal
    moves masked (``info["action_mask"]``, ``action_masks()``).

    **Observation Space.** ``"index"`` ``Discrete(num_states)``; ``"features"`` ``Box(7,)``
    (the mission's 8 with ``moves_left``); ``"index-time"`` ``Discrete(num_states * (max_steps
    + 1))`` and ``"features-time"`` ``Box(8,)`` with ``steps_left`` (grid and up/down).

    **Rewards.** The grid's ``markov`` rule: the cell's sigmoid link reward minus the step's
    energy cost, plus ``grid.landing_bonus`` at B (or the ``paper`` rule); the up/down MDP the
    same plus ``updown.landing_bonus``; the mission the user metric with its landing rules.

    **Starting State.** A (``grid.start``), column 0, the start cell; the reset draws nothing.

    **Episode End.** Terminated at B / the last column / on landing or at ``T``; truncated at
    aru's step limit ``max_steps`` (the grid), which is ``spec.max_episode_steps``;
    ``gym.make(..., max_episode_steps=K)`` sets it (or the mission's budget).

    **Information.** ``state``, ``link_metric``, ``position_m``, ``flight_length_m``,
    ``flight_time_s``, ``energy_j``, ``action_mask``.

    **Arguments.** ``config``, ``observation``, ``render_mode``, ``max_episode_steps`` (above).

    **Version History.** v0: aru 0.1.
    """

    metadata: dict[str, Any] = {"render_modes": ["ansi", "rgb_array"], "render_fps": 4}

    def __init__(
        self,
        scenario: str = "grid",
        config: Any = None,
        observation: str = "index",
        render_mode: str | None = None,
        max_episode_steps: int | None = None,
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode = {render_mode!r} is not one of: None, "
                + ", ".join(repr(m) for m in self.metadata["render_modes"])
            )
        self._spec = None
        self._build(scenario, config, observation, max_episode_steps)
        self._init_kwargs = {
            "scenario": scenario,
            "config": copy.deepcopy(config),
            "observation": observation,
            "render_mode": render_mode,
        }
        if max_episode_steps is not None:
            self._init_kwargs["max_episode_steps"] = max_episode_steps
        self.render_mode = render_mode
        self._closed = False
        self._warned_ended = False

    def _build(
        self, scenario: str, config: Any, observation: str, max_episode_steps: int | None
    ) -> None:
        # The core first: it refuses any config it cannot read (a dict nested too deep or
        # containing itself, which deepcopy could not copy) with a ConfigError.
        if isinstance(max_episode_steps, bool) or not (
            max_episode_steps is None or isinstance(max_episode_steps, (int, np.integer))
        ):
            raise TypeError(
                f"max_episode_steps must be an int or None, got {type(max_episode_steps).__name__}"
            )
        self._core = _aru.Env(
            scenario,
            config,
            observation,
            origin=f"UavEnv(scenario={scenario!r})",
            max_steps=None if max_episode_steps is None else int(max_episode_steps),
        )
        info = self._core.info
        self.observation_space = observation_space_of(info)
        self.action_space = (
            LegalDiscrete(info.num_actions, self._core)
            if info.masks_actions
            else spaces.Discrete(info.num_actions)
        )
        # The mission's flight cannot go on after it ends (the core refuses the step).
        self._steps_after_end = info.scenario != "mission"

    @property
    def spec(self) -> Any:
        """Gymnasium's ``EnvSpec`` (set by ``gymnasium.make``), its ``max_episode_steps``
        aru's own step limit ``max_steps``. ``gymnasium.make(id, max_episode_steps=K)`` sets
        aru's limit to ``K`` (``grid.max_steps``; the mission's ``mission.budget_moves``; the
        up/down MDP refuses another length than its own), so the optimum follows, and
        Gymnasium's ``TimeLimit`` is stacked at that same limit."""
        return self._spec

    @spec.setter
    def spec(self, value: Any) -> None:
        if value is None:
            self._spec = None
            return
        k = make_max_episode_steps()
        if k is not None and k != self.max_steps:
            kw = self._init_kwargs
            self._build(kw["scenario"], kw["config"], kw["observation"], k)
            kw["max_episode_steps"] = k
        if k is not None or value.max_episode_steps != self.max_steps or (
            "max_episode_steps" in self._init_kwargs
            and value.kwargs.get("max_episode_steps") != self._init_kwargs["max_episode_steps"]
        ):
            value = copy.deepcopy(value)
            value.max_episode_steps = self.max_steps
            if "max_episode_steps" in self._init_kwargs:
                value.kwargs = {**value.kwargs, "max_episode_steps": self.max_steps}
        self._spec = value

    # ---- Gymnasium's API -----------------------------------------------------------------

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        """Starts an episode at A. See the module docs for how ``seed`` maps onto aru's
        streams; ``options`` may hold ``"stream"``: ``"learning"`` (default) or
        ``"evaluation"``, read with a seed."""
        super().reset(seed=seed)
        self._check_open()
        options = check_options(options, SINGLE_OPTIONS)
        stream = stream_of(options, seed=seed, needs_seed=True)
        seed_one(self._core, seed, stream, self.np_random, self.np_random_seed)
        self._warned_ended = False
        return self._core.reset()

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        """One move; ``action`` an int in ``action_space``, legal in the current state
        (``info["action_mask"]``; an illegal one raises ``ValueError``)."""
        core = self._core
        if core.ended and not self._warned_ended and self._steps_after_end:
            self._warned_ended = True
            gym.logger.warn(
                "step() called after the episode ended (terminated or truncated); "
                "call reset() to start a new one"
            )
        return core.step(action)

    def render(self) -> np.ndarray | str | None:
        """The current frame: an ``(H, W, 3)`` uint8 array (``"rgb_array"``) or text
        (``"ansi"``)."""
        if self.render_mode is None:
            gym.logger.warn(
                "render() called without a render_mode; create the environment with "
                'render_mode="rgb_array" or "ansi"'
            )
            return None
        self._check_open()
        if self.render_mode == "ansi":
            return self._core.render_ansi()
        return self._core.render_rgb()

    def close(self) -> None:
        """Releases nothing that needs releasing; calling it again is harmless."""
        self._closed = True

    # ---- aru's additions -----------------------------------------------------------------

    @property
    def aru_rng(self) -> StreamDraws:
        """Draws from this environment's aru stream (for agents that reproduce aru's
        learners)."""
        return StreamDraws(self._core)

    @property
    def state(self) -> int:
        """The current state."""
        return self._core.state

    def action_masks(self) -> np.ndarray:
        """The legal actions of the current state: an int8 array of ``num_actions``, 1 for a
        legal action (``info["action_mask"]``; sb3-contrib's ``MaskablePPO`` calls this)."""
        return self._core.action_mask()

    # ---- Python conventions --------------------------------------------------------------

    def __repr__(self) -> str:
        return (
            f"UavEnv(scenario={self.scenario!r}, states={self.num_states}, "
            f"actions={self.num_actions}, observation={self.observation!r}, "
            f"render_mode={self.render_mode!r})"
        )

    def __getstate__(self) -> dict[str, Any]:
        # A pickled environment comes back freshly built from the same arguments: reset it.
        return {"init_kwargs": self._init_kwargs, "spec": self.spec}

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__init__(**state["init_kwargs"])
        self._spec = state["spec"]

    def __deepcopy__(self, memo: dict[int, Any]) -> UavEnv:
        # A deep copy keeps the episode and the stream (the Rust state is cloned).
        new = type(self).__new__(type(self))
        memo[id(self)] = new
        for k, v in self.__dict__.items():
            setattr(new, k, copy.deepcopy(v, memo))
        return new

    def _check_open(self) -> None:
        if self._closed:
            raise RuntimeError("the environment is closed")
