"""Writes the benchmark's frozen task configurations, python/aru/tasks/ID.toml: every key of
the configuration as `aru config show` prints it for the task's overrides, so that a task
never follows a default that changes later (run once per new task id; a task's file is never
edited after it is published: a change is a new id, `-v1`).

    python python/bench/freeze_tasks.py [ID ...]

Scene files are copied next to the task and named relatively."""

from __future__ import annotations

import re
import shutil
import sys
from pathlib import Path

import aru

ROOT = Path(__file__).resolve().parents[2]
OUT = ROOT / "python" / "aru" / "tasks"
SCENES = ROOT / "examples" / "scenes"

#: Each task's overrides over the embedded defaults at the time it was frozen.
DEFINITIONS: dict[str, object] = {
    "grid10-v0": {"rl.scenario": "grid", "grid.cells_x": 10, "grid.cells_y": 10},
    "grid20-v0": {"rl.scenario": "grid", "grid.cells_x": 20, "grid.cells_y": 20},
    "grid40-v0": {"rl.scenario": "grid", "grid.cells_x": 40, "grid.cells_y": 40},
    "grid3d-v0": {
        "rl.scenario": "grid",
        "grid.cells_x": 10,
        "grid.cells_y": 10,
        "grid.altitude_levels_m": [100.0, 150.0, 200.0],
    },
    "city-v0": (str(SCENES / "city.toml"), {"rl.scenario": "grid", "grid.cells_x": 20, "grid.cells_y": 20}),
    "updown-v0": {"rl.scenario": "updown"},
    # The optimum hovers, then lands just in time: no stationary policy attains it.
    "timed-v0": {
        "rl.scenario": "grid",
        "grid.cells_x": 10,
        "grid.cells_y": 10,
        "grid.energy_weight": 0.2,
        "grid.landing_bonus": 5.0,
    },
    "mission-v0": (str(SCENES / "bayerlein2018.toml"), {"rl.scenario": "mission"}),
}


def freeze(task_id: str) -> Path:
    text = aru.config_toml(DEFINITIONS[task_id])
    m = re.search(r'^file = "(.+)"$', text, flags=re.M)
    if m and m.group(1):
        scene = Path(m.group(1))
        shutil.copyfile(scene, OUT / scene.name)
        text = text.replace(m.group(0), f'file = "{scene.name}"')
    header = (
        f"# aru benchmark task {task_id}: frozen by python/bench/freeze_tasks.py; never edit\n"
        "# (a change is a new id). Every key is explicit, so no later default can change it.\n"
    )
    path = OUT / f"{task_id}.toml"
    path.write_text(header + text)
    return path


if __name__ == "__main__":
    for t in sys.argv[1:] or list(DEFINITIONS):
        print(freeze(t))
