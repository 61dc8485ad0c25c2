"""The scenario's attributes on every environment class, declared once.

The native module's :class:`aru._aru.ScenarioInfo` holds what a built scenario is (its sizes,
names and units, its configuration, the geometry and features of its states, its known model,
``aru train``'s optimum and policy returns); the native single and vector envs expose it as
``info``. :class:`ScenarioAttributes` gives a class with a native core (``self._core``) every
name of :data:`SCENARIO_INFO`, read from ``self._core.info``: the read-only values as
attributes, the methods as methods (``env.max_steps``, ``env.optimum()``).
"""

from __future__ import annotations

from typing import Any

from . import _aru

__all__ = ["SCENARIO_INFO", "ScenarioAttributes"]

#: The names every environment class reads from its scenario (``aru._aru.ScenarioInfo``).
SCENARIO_INFO = (
    "scenario",
    "observation",
    "num_states",
    "num_observations",
    "num_actions",
    "max_steps",
    "start_state",
    "shortest_steps",
    "action_names",
    "feature_names",
    "feature_low",
    "feature_high",
    "masks_actions",
    "metric_name",
    "metric_unit",
    "speed_mps",
    "power_w",
    "config",
    "config_toml",
    "is_goal",
    "centres_m",
    "state_features",
    "expected_metric",
    "expected_reward",
    "grid_parameters",
    "known_model",
    "optimum",
    "best_expected_return",
    "policy_expected_return",
    "stochastic_policy_expected_return",
    "time_policy_expected_return",
    "optimal_values",
    "optimal_policy",
    "legal_actions",
)


class _FromInfo:
    """One name of :data:`SCENARIO_INFO`, read from ``obj._core.info`` (read-only)."""

    def __init__(self, name: str) -> None:
        self.name = name
        self.__doc__ = getattr(_aru.ScenarioInfo, name).__doc__

    def __get__(self, obj: Any, owner: type | None = None) -> Any:
        if obj is None:
            return self
        return getattr(obj._core.info, self.name)

    def __set__(self, obj: Any, value: Any) -> None:
        raise AttributeError(f"{self.name!r} is read-only: it is the scenario's (set config=)")

    def __repr__(self) -> str:
        return f"<scenario attribute {self.name!r}>"


class ScenarioAttributes:
    """Every name of :data:`SCENARIO_INFO`, read from ``self._core.info``."""

    __slots__ = ()


for _name in SCENARIO_INFO:
    setattr(ScenarioAttributes, _name, _FromInfo(_name))
del _name
