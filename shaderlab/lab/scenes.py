"""The hidden scenes of an exercise: its variations drawn with a staff seed, and staff
scene files made fit for it (used by staff.py and by the grading child, sandbox.py)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from shaderlab.io.scenefile import SceneFileError, load_scene
from shaderlab.lab.model import Exercise, LabError, LabScene


def hidden_scenes(exercise: Exercise, seed: int | None = None, scene_files=()) -> list:
    """The hidden scenes: the exercise's variations drawn with a staff seed (cameras, lights,
    materials), and staff scene files (.toml, see shaderlab/io/scenefile.py, or folders of
    them) made fit for the exercise by its prepare()."""
    out = list(exercise.hidden(np.random.default_rng(seed))) if seed is not None else []
    for path in scene_paths(scene_files):
        try:
            scene, options = load_scene(path)
            scene, options = exercise.prepare(scene, options)
        except (SceneFileError, ValueError, FileNotFoundError) as exc:
            raise LabError(f"{path}: cannot be a scene of exercise {exercise.name!r}: {exc}") from None
        out.append(LabScene(f"hidden {path.stem}", scene, options, hidden=True))
    return out


def scene_paths(items) -> list:
    paths = []
    for item in items:
        p = Path(item)
        if p.is_dir():
            found = sorted(p.glob("*.toml"))
            if not found:
                raise LabError(f"{p}: no .toml scene files in this folder")
            paths += found
        elif p.is_file():
            paths.append(p)
        else:
            raise LabError(f"{p}: no such scene file or folder")
    return paths
