"""``ispace-viz check``: validate scene files, every problem one line on stderr (exit 0 if all are
valid, 2 otherwise)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ispace_viz.learn.results import learn_value_problems
from ispace_viz.scene import LoadedScene, SceneError, parse_scene, parse_toml, read_source

HELP = "validate scene files (including the values of their [learn] table), one line per problem"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("scenes", nargs="+", help="scene files (TOML)")


def check_file(path: str) -> tuple[LoadedScene | None, list[SceneError]]:
    """The loaded scene (None if it has a problem) and every problem of the file (in the order they are checked)."""
    try:
        data = parse_toml(read_source(path), path)
    except SceneError as e:
        return None, [e]
    loaded, problems = None, []
    try:
        loaded = parse_scene(data, path, Path(path).stem)
    except SceneError as e:
        problems = list(e.problems)
    learn = data.get("learn")
    if isinstance(learn, dict):  # the learner's defaults: check their values too
        problems += learn_value_problems(learn, path)
    return (None if problems else loaded), problems


def main(args: argparse.Namespace) -> int:
    bad = 0
    for path in map(str, args.scenes):
        loaded, problems = check_file(path)
        for e in problems:
            print(f"error: {e}", file=sys.stderr)
        if loaded is None:
            bad += 1
            continue
        for w in loaded.warnings:
            print(f"warning: {w}", file=sys.stderr)
        sc = loaded.scene
        print(f"ok: {path}: '{sc.name}', {len(sc.obstacles)} zone(s), room {sc.room[0]:g}×{sc.room[1]:g} m")
    return 2 if bad else 0
