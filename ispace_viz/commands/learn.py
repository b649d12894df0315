"""``ispace-viz learn``: teach, trace, fit the models (PBG and VFB by default), replay, compare (docs/learn.md)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ispace_viz.api.learning import learn_config, learn_on
from ispace_viz.commands.progress import ProgressReporter
from ispace_viz.commands.tables import table, wrap
from ispace_viz.jsonout import dumps
from ispace_viz.learn.models import DEFAULT_MODELS, KINDS, LABELS
from ispace_viz.learn.pipeline import SCENE_KEYS, LearnConfig, learn_styles
from ispace_viz.learn.storage import save_result
from ispace_viz.learn.teachers import TEACHERS
from ispace_viz.scene import SceneError, load_scene

HELP = "learn a teacher's strategy with the PBG and VFB models (or --models), replay them and compare"

#: CLI option → LearnConfig field (None defaults: the scene's [learn] table, then LearnConfig's).
OPTIONS = {key: key for key in (*SCENE_KEYS, "fov_deg", "replay_fd_step")}


def _one_line_error(prog: str):
    def error(message: str):
        print(f"error: {prog}: {message} (see --help)", file=sys.stderr)
        sys.exit(2)

    return error


def add_arguments(p: argparse.ArgumentParser) -> None:
    d = LearnConfig()
    p.error = _one_line_error(p.prog)  # a bad option is one line on stderr, exit 2 (no usage block)
    p.add_argument("scene", help="scene file (TOML); its optional [learn] table gives defaults")
    p.add_argument("--teacher", choices=(*TEACHERS, "all"), default=None,
                   help=f"teacher to learn from (default {d.teacher}); 'all' learns each and compares them")
    p.add_argument("--starts", type=int, default=None, metavar="N",
                   help=f"teacher runs: the scene's start + N−1 seeded others (default {d.starts})")
    p.add_argument("--Z", type=int, default=None, help=f"scanned lines (default {d.Z})")
    p.add_argument("--J", type=int, default=None, help=f"fuzzy sets per line (default {d.J})")
    p.add_argument("--noise", type=float, default=None, metavar="M", help=f"tracking noise σ, m (default {d.noise})")
    p.add_argument("--seed", type=int, default=None, metavar="S",
                   help=f"seed of the start poses and noise (default {d.seed})")
    p.add_argument("--r-max", dest="r_max", type=float, default=None, metavar="M",
                   help=f"scan range R_max, m (default {d.r_max})")
    p.add_argument("--ridge", type=float, default=None, metavar="λ", help=f"ridge λ (default {d.ridge})")
    p.add_argument("--fov-deg", dest="fov_deg", type=float, default=None, metavar="DEG",
                   help=f"scanned sector around the goal direction, deg (default {d.fov_deg:g})")
    p.add_argument("--replay-fd-step", dest="replay_fd_step", type=float, default=None, metavar="M",
                   help="central-difference step for S in the replays, m (default 0: S = 0)")
    p.add_argument("--models", default=None, metavar="LIST",
                   help=f"comma-separated models to fit, from {','.join(KINDS)} (default {','.join(DEFAULT_MODELS)}): "
                        "pbg gives every scan line its own weights; pbg-shared is the paper's PBG, one potential "
                        "function w(x) for every line (J+1 parameters); vfb a free 2-vector per line and fuzzy set")
    p.add_argument("--safety", action="store_true",
                   help="enable the optional safety layer in the replays (off by default)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="TABLE.KEY=VALUE",
                   help="override a scene value, VALUE parsed as TOML (repeatable)")
    p.add_argument("--json", action="store_true", help="print exactly one JSON object on stdout")
    p.add_argument("--out", metavar="DIR",
                   help="save the runs and the fitted models to DIR (loadable for replay)")
    p.add_argument("--quiet", action="store_true", help="no progress line on stderr")


def build_config(args: argparse.Namespace, raw: dict, source: str) -> LearnConfig:
    """Scene [learn] defaults, then the command-line options; bad values → SceneError naming the option."""
    given = {f: getattr(args, opt) for opt, f in OPTIONS.items() if getattr(args, opt, None) is not None}
    if given.get("teacher") == "all":
        del given["teacher"]
    if args.safety:
        given["safety"] = True
    if getattr(args, "models", None) is not None:
        given["models"] = args.models
    return learn_config(raw, source, given, name=lambda key: "--" + key.replace("_", "-"))


def _f(v, fmt: str) -> str:
    return "-" if v is None else format(v, fmt)


def format_table(m: dict, source: str) -> str:
    """The teacher / model comparison table (one column per selected model)."""
    t, cfg = m["teacher"], m["config"]
    kinds = [k for k in cfg.get("models", DEFAULT_MODELS) if k in m]
    head = [wrap(f"scene    {m['scene']}  ({source})", 9),
            wrap(f"teacher  {t['style']}: {t['starts']} runs ({t['train_starts']} train / "
                 f"{t['test_starts']} held out), {t['runs_reached_goal']} reached the goal; "
                 f"{t['traced_samples']} traced samples "
                 f"(Z={cfg['Z']}, J={cfg['J']}, R_max={cfg['r_max']:g} m, noise {cfg['noise']:g} m)", 9),
            ""]
    rows: list[list[str]] = []

    def row(label: str, tv: str, key: str, fmt: str) -> None:
        rows.append([label, tv, *(_f(m[k].get(key), fmt) for k in kinds)])

    row("train angle error °  med", "", "train_angle_error_deg", ".2f")
    row("                     p90", "", "train_angle_error_p90_deg", ".2f")
    row("test angle error °   med", "", "test_angle_error_deg", ".2f")
    row("                     p90", "", "test_angle_error_p90_deg", ".2f")
    if cfg["noise"] > 0:
        row("  vs noise-free motion med", "", "test_angle_error_clean_deg", ".2f")
    row("mean deviation m", "0", "mean_deviation", ".3f")
    row("max deviation m", "0", "max_deviation", ".3f")

    def goal(s: dict) -> str:
        return f"{s['time_to_goal']:.1f} s" if s["reached_goal"] else s["end_reason"]

    runs = [t, *(m[k] for k in kinds)]
    rows.append(["goal reached", *(goal(s) for s in runs)])
    yn = lambda s: "YES" if s["entered_zone"] else "no"  # noqa: E731
    rows.append(["zone entered", *(yn(s) for s in runs)])
    rows.append(["min clearance m", *(_f(s["min_clearance"], ".3f") for s in runs)])
    rows.append(["heading TV rad", *(f"{s['heading_tv']:.2f}" for s in runs)])
    n_ho = m[kinds[0]].get("heldout_starts", 0)
    if n_ho:
        row(f"held-out replays ({n_ho}) dev m", "0", "heldout_mean_deviation", ".3f")
        rows.append(["  reached goal / entered", "",
                     *(f"{m[k]['heldout_reached_goal']} / {m[k]['heldout_entered_zone']}" for k in kinds)])
    row("parameters", "", "n_params", "d")
    row("fit s", "", "fit_seconds", ".3f")
    row("replay s", "", "replay_seconds", ".2f")
    tail = ["", wrap("timings  " + ", ".join(f"{k[:-2].replace('_', ' ')} {v:.2f} s" for k, v in m["timings"].items()),
                     9)]
    if m[kinds[0]].get("safety_layer"):
        tail.append("note     the optional safety layer was ON in the replays")
    return "\n".join([*head, table(["", "teacher", *(LABELS[k] for k in kinds)], rows), *tail])


def main(args: argparse.Namespace) -> int:
    loaded = load_scene(args.scene, args.overrides)
    for w in loaded.warnings:
        print(f"warning: {w}", file=sys.stderr)
    cfg = build_config(args, loaded.raw, loaded.scene.source)
    if args.out:  # fail before spending seconds on learning
        try:
            Path(args.out).mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise SceneError("--out", str(args.out), f"cannot create the folder ({e.strerror or e})") from None
    line = ProgressReporter("learn", enabled=not args.quiet, plain=lambda frac, msg, _s: f"[{100 * frac:3.0f}%] {msg}")
    if args.teacher == "all":
        return _main_all(args, loaded.scene, cfg, line)
    try:
        result = learn_on(loaded.scene, cfg, progress=line)  # the API's learning, as iv.learn
    finally:
        line.close()
    if args.out:
        try:
            save_result(result, args.out)
        except OSError as e:
            raise SceneError("--out", str(args.out), f"cannot write ({e.strerror or e})") from None
    if args.json:
        print(dumps(result.metrics))
    else:
        print(format_table(result.metrics, loaded.scene.source))
        if args.out:
            print(f"saved    {args.out}  (scene.toml, teacher/{'/'.join(cfg.models)}.npz, models.npz, summary.json)")
    return 0


def format_styles(cmp: dict, source: str) -> str:
    """The strategy comparison of ``--teacher all``: who stays closest to whom."""
    names = list(cmp["teachers"])
    first = cmp["teachers"][names[0]]["teacher"]
    kinds = list(cmp["cross_deviation"])
    main = "vfb" if "vfb" in kinds else kinds[-1]
    head = [wrap(f"scene    {cmp['scene']}  ({source})", 9),
            wrap(f"teachers {', '.join(names)}: {first['starts']} runs each ({first['train_starts']} train / "
                 f"{first['test_starts']} held out)", 9), "",
            f"{LABELS[main]} replay: mean distance (m) to each teacher's path  (* = its own teacher)"]
    cross = [[a, *(f"{cmp['cross_deviation'][main][a][b]:.3f}{'*' if a == b else ' '}" for b in names)]
             for a in names]

    def gz(x: dict) -> str:
        return f"{'yes' if x['reached_goal'] else 'no'}/{'YES' if x['entered_zone'] else 'no'}"

    per = []  # a row per teacher and measure, a column per model: as narrow for three models as for one
    for a in names:
        ms = [cmp["teachers"][a][k] for k in kinds]
        per += [[a, "test angle error °", *(_f(x["test_angle_error_deg"], ".2f") for x in ms)],
                ["", "mean deviation m", *(f"{x['mean_deviation']:.3f}" for x in ms)],
                ["", "goal reached / zone", *(gz(x) for x in ms)]]
    total = sum(m["timings"]["total_s"] for m in cmp["teachers"].values())
    return "\n".join([*head, table(["learned from", *names], cross, justify=["left"] * (len(names) + 1)), "",
                      table(["learned from", "", *(LABELS[k] for k in kinds)], per,
                            justify=["left", "left", *["right"] * len(kinds)]),
                      "", f"timings  {total:.2f} s for {len(names)} teachers"])


def _main_all(args: argparse.Namespace, scene, cfg: LearnConfig, line: ProgressReporter) -> int:
    try:
        results, cmp = learn_styles(scene, cfg, progress=line)
    except ValueError as e:
        line.close()
        raise SceneError(scene.source, "", str(e)) from None
    line.close()
    if args.out:
        for name, r in results.items():
            save_result(r, Path(args.out) / name)
    print(dumps(cmp) if args.json else format_styles(cmp, scene.source))
    if args.out and not args.json:
        print(f"saved    {args.out}/<teacher>/  ({', '.join(results)})")
    return 0

