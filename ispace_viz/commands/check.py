"""``ispace-viz check``: validate scene files (exit 0 if all are valid, 2 otherwise)."""

from __future__ import annotations

import argparse
import sys

from ispace_viz.learn.pipeline import config_from_scene
from ispace_viz.scene import SceneError, load_scene

HELP = "validate scene files (including the values of their [learn] table)"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("scenes", nargs="+", help="scene files (TOML)")


def main(args: argparse.Namespace) -> int:
    bad = 0
    for path in args.scenes:
        try:
            loaded = load_scene(path)
            if "learn" in loaded.raw:  # the learner's defaults: check their values too
                config_from_scene(loaded.raw["learn"], str(path))
        except SceneError as e:
            print(f"error: {e}", file=sys.stderr)
            bad += 1
            continue
        for w in loaded.warnings:
            print(f"warning: {w}", file=sys.stderr)
        sc = loaded.scene
        print(f"ok: {path}: '{sc.name}', {len(sc.obstacles)} zone(s), room {sc.room[0]:g}×{sc.room[1]:g} m")
    return 2 if bad else 0
