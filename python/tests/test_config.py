"""`config=`: a TOML path, a dict of dotted keys or (path, dict), read as the CLI reads
--config and --set, with aru's own validation and messages as ValueError."""

from __future__ import annotations

import numpy as np
import pytest
import gymnasium as gym

import aru


def test_dict_of_dotted_keys_sets_the_keys():
    env = aru.UavEnv(config={"grid.cells_x": 7, "grid.cells_y": 3})
    assert env.num_states == 21
    assert env.config["grid"]["cells_x"] == 7
    assert env.config["grid"]["cells_y"] == 3


def test_nested_dicts_and_numpy_scalars_are_accepted():
    env = aru.UavEnv(config={"grid": {"cells_x": np.int64(4), "cells_y": 4}, "uav.altitude_m": np.float64(120.0)})
    assert env.num_states == 16
    assert env.config["uav"]["altitude_m"] == 120.0


def test_toml_path_then_dict_overrides(tmp_path):
    path = tmp_path / "my.toml"
    path.write_text("[grid]\ncells_x = 9\ncells_y = 9\nmax_steps = 50\n")
    env = aru.UavEnv(config=path)
    assert env.num_states == 81 and env.max_steps == 50
    env = aru.UavEnv(config=(str(path), {"grid.cells_y": 2}))
    assert env.num_states == 18 and env.max_steps == 50


def test_the_same_text_as_the_cli_config_file(tmp_path):
    # The checked configuration printed as TOML loads back to the same configuration.
    env = aru.UavEnv(config={"grid.cells_x": 8, "grid.reward_rule": "paper"})
    path = tmp_path / "saved.toml"
    path.write_text(env.config_toml)
    again = aru.UavEnv(config=path)
    assert again.config == env.config
    assert aru.config_toml(path) == env.config_toml


def test_out_of_range_value_is_a_value_error_naming_key_origin_and_range():
    with pytest.raises(ValueError) as e:
        aru.UavEnv(config={"grid.cells_x": 0})
    msg = str(e.value)
    assert isinstance(e.value, aru.ConfigError)
    assert "grid.cells_x" in msg
    assert "config['grid.cells_x']" in msg or 'config["grid.cells_x"]' in msg
    assert "2 to 1000" in msg or "1 to 1000" in msg


def test_every_problem_at_once_with_file_and_line(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text("[grid]\ncells_x = 5\ncels_y = 3\n\n[uav]\naltitude_m = -4.0\n")
    with pytest.raises(aru.ConfigError) as e:
        aru.UavEnv(config=path)
    msg = str(e.value)
    assert "problems" in msg
    assert "cels_y" in msg and "did you mean `grid.cells_y`" in msg
    assert f"{path} line 3" in msg
    assert "uav.altitude_m" in msg and "line 6" in msg


def test_wrong_type_names_the_expected_type():
    with pytest.raises(aru.ConfigError, match=r"grid.path_loss_table.*true or false"):
        aru.UavEnv(config={"grid.path_loss_table": "yes please"})


def test_unreadable_file_and_bad_argument_types():
    with pytest.raises(aru.ConfigError, match="config: cannot read /nonexistent/aru.toml"):
        aru.UavEnv(config="/nonexistent/aru.toml")
    with pytest.raises(TypeError, match="config"):
        aru.UavEnv(config=3.5)
    with pytest.raises(aru.ConfigError, match="None is not a configuration value"):
        aru.UavEnv(config={"grid.cells_x": None})
    with pytest.raises(TypeError, match=r"tuple \(or a list, as JSON gives it back\) must be \(path, dict\)"):
        aru.UavEnv(config=("a", {}, "b"))


def test_bad_keyword_arguments_name_the_allowed_values():
    with pytest.raises(ValueError, match=r"observation.*\"index\", \"features\""):
        aru.UavEnv(observation="pixels")
    with pytest.raises(ValueError, match="render_mode"):
        aru.UavEnv(render_mode="human")
    with pytest.raises(aru.ConfigError, match="rl.scenario"):
        aru.UavEnv(scenario="maze")
    with pytest.raises(ValueError, match=r"num_envs = 0 is out of range"):
        aru.UavVectorEnv(num_envs=0)


def test_gymnasium_make_passes_config_through():
    env = gym.make("aru/UavGrid-v0", config={"grid.cells_x": 3, "grid.cells_y": 3})
    assert env.unwrapped.num_states == 9
    with pytest.raises(ValueError, match="grid.goal"):
        gym.make("aru/UavGrid-v0", config={"grid.goal": [9, 9]})


def test_a_key_arriving_later_passes_through_unchanged():
    # Keys are aru's: an unknown one is refused by aru's loader with the nearest known key,
    # and a key added to default.toml later (as grid.landing_bonus was) needs no change here.
    with pytest.raises(aru.ConfigError, match="did you mean `grid.landing_bonus`"):
        aru.UavEnv(config={"grid.landing_bonu": 1.0})


SCENES = __import__("pathlib").Path(__file__).resolve().parents[2] / "examples" / "scenes"


def test_a_scene_file_is_read_relative_to_its_toml_and_blocks_cells(tmp_path):
    # corridor.toml names corridor.geojson relative to itself: a 5 x 5 grid whose wall forces
    # a 12-move detour (examples/scenes).
    env = aru.UavEnv(config=SCENES / "corridor.toml")
    assert env.config["scene"]["file"].endswith("corridor.geojson")
    assert env.num_states == 25
    with pytest.raises(ValueError, match="scene.file"):
        aru.UavEnv(config={"scene.file": str(tmp_path / "missing.geojson")})


def test_cyclic_and_deep_dicts_and_lists_raise_config_error():
    """Issue 23 row 15: these used to recurse until CPython crashed (SIGSEGV)."""
    cyclic: dict = {}
    cyclic["grid"] = cyclic
    with pytest.raises(aru.ConfigError, match="nests deeper than 8 levels"):
        aru.UavEnv(config=cyclic)
    deep: dict = {}
    cur = deep
    for _ in range(100_000):
        cur["a"] = {}
        cur = cur["a"]
    with pytest.raises(aru.ConfigError, match="nests deeper"):
        aru.UavEnv(config=deep)
    lst: list = []
    lst.append(lst)
    with pytest.raises(aru.ConfigError, match="lists nest deeper"):
        aru.UavEnv(config={"grid.altitude_levels_m": lst})
