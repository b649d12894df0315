"""Print the measured tables of docs/learn.md (markdown), re-measured from the current code.

usage: python scripts/learn_tables.py [--quick]

Each table is what ``learn_scene`` returns on the shipped scenes with the settings named in its
rows (the single-scene tables of docs/learn.md are ``ispace-viz learn SCENE`` itself). ``--quick``
runs only the first two seeds of the seed table.
"""

from __future__ import annotations

import sys
import time
from dataclasses import replace
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from ispace_viz.figures.fig6_long_wall import along_wall_numbers  # noqa: E402
from ispace_viz.learn.models import KINDS  # noqa: E402
from ispace_viz.learn.pipeline import LearnConfig, compare_styles, config_from_scene, learn_scene  # noqa: E402
from ispace_viz.learn.teachers import TEACHERS  # noqa: E402
from ispace_viz.scene import load_scene  # noqa: E402


def scene_and_cfg(name: str):
    loaded = load_scene(ROOT / "scenes" / f"{name}.toml")
    return loaded.scene, LearnConfig(**config_from_scene(loaded.raw.get("learn", {}), loaded.scene.source))


def f(v, spec=".2f") -> str:
    return "-" if v is None else format(v, spec)


def sides_table(starts: int = 8) -> None:
    """On which side the traffic styles pass the nearby zones (steps within 0.8 m of a zone)."""
    import numpy as np

    from ispace_viz.core.run.engine import run_episodes
    from ispace_viz.learn.teachers import passing_sides, teacher_controller
    from ispace_viz.learn.tracing import start_poses

    print("| scene | keep-right: zone on its right | keep-left: zone on its left | runs reached goal / entered zone |")
    print("|---|---|---|---|")
    for name in ("paper_fig9", "corridor", "cluttered_room", "two_ellipses_passage", "symmetric_pair", "long_wall",
                 "single_ellipse"):
        scene, cfg = scene_and_cfg(name)
        cells, reached, entered = [], 0, 0
        for style, kept in (("keep-right", 0), ("keep-left", 1)):
            runs = run_episodes(scene, teacher_controller(scene, style, cfg.fd_step),
                           start_poses(scene, starts, cfg.seed, cfg.start_spread))
            sides = np.array([passing_sides(np.column_stack([r.x, r.y]), scene) for r in runs]).sum(axis=0)
            cells.append(f"{100 * sides[kept] / max(sides.sum(), 1):.0f}% of {sides.sum()} steps")
            reached += sum(r.end_reason == "goal" for r in runs)
            entered += sum(bool(np.any(r.clearance < 0)) for r in runs)
        print(f"| {name} | {cells[0]} | {cells[1]} | {reached}/{2 * starts} / {entered} |", flush=True)


def styles_table() -> None:
    scene, cfg = scene_and_cfg("paper_fig9")
    results = {t: learn_scene(scene, replace(cfg, teacher=t)) for t in TEACHERS}
    cmp = compare_styles(results)
    print("| VFB learned from ↓ / mean distance (m) to teacher → | " + " | ".join(TEACHERS)
          + " | PBG to own | VFB test err ° | PBG test err ° | teacher runs reached / entered |")
    print("|---" * (len(TEACHERS) + 5) + "|")
    for a in TEACHERS:
        vfb = cmp["cross_deviation"]["vfb"][a]
        row = [f"**{vfb[b]:.3f}**" if a == b else f"{vfb[b]:.3f}" for b in TEACHERS]
        m = results[a].metrics
        print(f"| {a} | " + " | ".join(row) + f" | {cmp['cross_deviation']['pbg'][a][a]:.3f} | "
              f"{f(m['vfb']['test_angle_error_deg'])} | {f(m['pbg']['test_angle_error_deg'])} | "
              f"{m['teacher']['runs_reached_goal']}/{m['teacher']['starts']} / {m['teacher']['runs_entered_zone']} |")


def variants_table() -> None:
    scene, cfg = scene_and_cfg("paper_fig9")
    rows = (("defaults (Z 16, J 5)", {}), ("Z 32, J 8", {"Z": 32, "J": 8}), ("noise 0.01 m", {"noise": 0.01}),
            ("noise 0.03 m", {"noise": 0.03}), ("front 180° sector", {"fov_deg": 180.0}), ("16 starts", {"starts": 16}))
    print("| settings | PBG test ° (med / p90) | VFB test ° (med / p90) | PBG vs noise-free | VFB vs noise-free "
          "| PBG mean dev m | VFB mean dev m | both reach goal, no zone | total s |")
    print("|---" * 9 + "|")
    for label, change in rows:
        m = learn_scene(scene, replace(cfg, **change)).metrics
        p, v = m["pbg"], m["vfb"]
        ok = all(x["reached_goal"] and not x["entered_zone"] for x in (p, v))
        print(f"| {label} | {f(p['test_angle_error_deg'])} / {f(p['test_angle_error_p90_deg'])} | "
              f"{f(v['test_angle_error_deg'])} / {f(v['test_angle_error_p90_deg'])} | "
              f"{f(p['test_angle_error_clean_deg'])} | {f(v['test_angle_error_clean_deg'])} | "
              f"{p['mean_deviation']:.3f} | {v['mean_deviation']:.3f} | {'yes' if ok else 'NO'} | "
              f"{m['timings']['total_s']:.1f} |")


def seeds_table(seeds) -> None:
    print("| scene | seed | test ° PBG / PBG-shared / VFB | mean dev m PBG / PBG-shared / VFB "
          "| held-out replays: dev m, entered (PBG / PBG-shared / VFB) "
          "| direction variation along the wall, rad (PBG / PBG-shared / VFB) "
          "| max error to teacher along the wall ° (PBG / PBG-shared / VFB) |")
    print("|---" * 7 + "|")
    for name in ("paper_fig9", "long_wall"):
        scene, cfg = scene_and_cfg(name)
        for seed in seeds:
            r = learn_scene(scene, replace(cfg, seed=seed, models=KINDS))
            m = r.metrics
            test = " / ".join(f(m[k]["test_angle_error_deg"]) for k in KINDS)
            dev = " / ".join(f"{m[k]['mean_deviation']:.3f}" for k in KINDS)
            ho = " / ".join(f"{m[k]['heldout_mean_deviation']:.3f}, {m[k]['heldout_entered_zone']}" for k in KINDS)
            if name == "long_wall":
                n, _ = along_wall_numbers(r, scene.obstacles[0])
                tv = " / ".join(f"{n[k]['heading_variation_rad']:.2f}" for k in KINDS)
                err = " / ".join(f"{n[k]['max_error_to_teacher_deg']:.1f}" for k in KINDS)
            else:
                tv = err = "-"
            print(f"| {name} | {seed} | {test} | {dev} | {ho} | {tv} | {err} |", flush=True)


if __name__ == "__main__":
    t0 = time.time()
    print("### traffic styles: passing sides (8 starts)\n")
    sides_table()
    print("\n### --teacher all on paper_fig9\n")
    styles_table()
    print("\n### variants on paper_fig9\n")
    variants_table()
    print("\n### seeds\n")
    seeds_table(range(2) if "--quick" in sys.argv else range(6))
    print(f"\n({time.time() - t0:.0f} s)")
