"""``ispace-viz learn``: teach, trace, fit PBG and VFB, replay both and compare (SPEC §6–7)."""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace

from ispace_viz.jsonout import dumps
from ispace_viz.learn.pipeline import LearnConfig, config_from_scene, learn_scene
from ispace_viz.learn.teachers import TEACHERS
from ispace_viz.scene import SceneError, load_scene

HELP = "learn a teacher's strategy with the PBG and VFB models, replay both and compare"

#: CLI option → LearnConfig field (None defaults: the scene's [learn] table, then LearnConfig's).
OPTIONS = {"teacher": "teacher", "starts": "starts", "Z": "Z", "J": "J", "noise": "noise", "seed": "seed",
           "r_max": "r_max", "ridge": "ridge", "fov_deg": "fov_deg", "replay_fd_step": "replay_fd_step"}


def add_arguments(p: argparse.ArgumentParser) -> None:
    d = LearnConfig()
    p.add_argument("scene", help="scene file (TOML); its optional [learn] table gives defaults")
    p.add_argument("--teacher", choices=TEACHERS, default=None, help=f"teacher to learn from (default {d.teacher})")
    p.add_argument("--starts", type=int, default=None,
                   help=f"teacher runs: the scene's start + N−1 seeded others (default {d.starts})")
    p.add_argument("--Z", type=int, default=None, help=f"scanned lines (default {d.Z})")
    p.add_argument("--J", type=int, default=None, help=f"fuzzy sets per line (default {d.J})")
    p.add_argument("--noise", type=float, default=None, help=f"tracking noise σ, m (default {d.noise})")
    p.add_argument("--seed", type=int, default=None, help=f"seed of the start poses and noise (default {d.seed})")
    p.add_argument("--r-max", dest="r_max", type=float, default=None, help=f"scan range R_max, m (default {d.r_max})")
    p.add_argument("--ridge", type=float, default=None, help=f"ridge λ (default {d.ridge})")
    p.add_argument("--fov-deg", dest="fov_deg", type=float, default=None,
                   help=f"scanned sector around the goal direction, deg (default {d.fov_deg:g})")
    p.add_argument("--replay-fd-step", dest="replay_fd_step", type=float, default=None,
                   help="central-difference step for S in the replays, m (default 0: S = 0)")
    p.add_argument("--safety", action="store_true",
                   help="enable the optional safety layer in the replays (off by default)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="TABLE.KEY=VALUE",
                   help="override a scene value, VALUE parsed as TOML (repeatable)")
    p.add_argument("--json", action="store_true", help="print exactly one JSON object on stdout")
    p.add_argument("--out", metavar="DIR",
                   help="save the three runs and the fitted models to DIR (loadable for replay)")
    p.add_argument("--quiet", action="store_true", help="no progress line on stderr")


class _ProgressLine:
    """One progress line on stderr (rewritten in place on a terminal, one line per phase otherwise)."""

    def __init__(self, enabled: bool) -> None:
        self.enabled = enabled
        self.tty = sys.stderr.isatty()
        self.last = ""

    def __call__(self, frac: float, msg: str) -> None:
        if not self.enabled:
            return
        if self.tty:
            sys.stderr.write(f"\r[{100 * frac:3.0f}%] {msg:<48}")
            sys.stderr.flush()
        elif msg != self.last:
            sys.stderr.write(f"[{100 * frac:3.0f}%] {msg}\n")
        self.last = msg

    def close(self) -> None:
        if self.enabled and self.tty:
            sys.stderr.write("\n")


def build_config(args: argparse.Namespace, raw: dict, source: str) -> LearnConfig:
    """Scene [learn] defaults, then the command-line options; bad values → SceneError."""
    cfg = LearnConfig(**config_from_scene(raw.get("learn", {}), source))
    given = {f: getattr(args, opt) for opt, f in OPTIONS.items() if getattr(args, opt, None) is not None}
    if args.safety:
        given["safety"] = True
    cfg = replace(cfg, **given)
    for key, msg in cfg.problems():
        raise SceneError("--" + key.replace("_", "-"), "", msg)
    return cfg


def _f(v, fmt: str) -> str:
    return "-" if v is None else format(v, fmt)


def format_table(m: dict, source: str) -> str:
    """The teacher / PBG / VFB comparison table."""
    t, cfg = m["teacher"], m["config"]
    rows = [f"scene    {m['scene']}  ({source})",
            f"teacher  {t['style']}: {t['starts']} runs ({t['train_starts']} train / {t['test_starts']} held out), "
            f"{t['runs_reached_goal']} reached the goal; {t['traced_samples']} traced samples "
            f"(Z={cfg['Z']}, J={cfg['J']}, R_max={cfg['r_max']:g} m, noise {cfg['noise']:g} m)",
            "",
            f"{'':26}{'teacher':>10}{'PBG':>10}{'VFB':>10}"]

    def row(label: str, tv: str, key: str, fmt: str) -> None:
        rows.append(f"{label:26}{tv:>10}" + "".join(f"{_f(m[k].get(key), fmt):>10}" for k in ("pbg", "vfb")))

    row("train angle error °  med", "", "train_angle_error_deg", ".2f")
    row("                     p90", "", "train_angle_error_p90_deg", ".2f")
    row("test angle error °   med", "", "test_angle_error_deg", ".2f")
    row("                     p90", "", "test_angle_error_p90_deg", ".2f")
    row("mean deviation m", "0", "mean_deviation", ".3f")
    row("max deviation m", "0", "max_deviation", ".3f")

    def goal(s: dict) -> str:
        return f"{s['time_to_goal']:.1f} s" if s["reached_goal"] else s["end_reason"]

    rows.append(f"{'goal reached':26}{goal(t):>10}{goal(m['pbg']):>10}{goal(m['vfb']):>10}")
    yn = lambda s: "YES" if s["entered_zone"] else "no"  # noqa: E731
    rows.append(f"{'zone entered':26}{yn(t):>10}{yn(m['pbg']):>10}{yn(m['vfb']):>10}")
    rows.append(f"{'min clearance m':26}{_f(t['min_clearance'], '.3f'):>10}"
                + "".join(f"{_f(m[k]['min_clearance'], '.3f'):>10}" for k in ("pbg", "vfb")))
    rows.append(f"{'heading TV rad':26}{t['heading_tv']:>10.2f}"
                + "".join(f"{m[k]['heading_tv']:>10.2f}" for k in ("pbg", "vfb")))
    row("fit s", "", "fit_seconds", ".3f")
    row("replay s", "", "replay_seconds", ".2f")
    tm = m["timings"]
    rows.append("")
    rows.append("timings  " + ", ".join(f"{k[:-2].replace('_', ' ')} {v:.2f} s" for k, v in tm.items()))
    if m["pbg"].get("safety_layer"):
        rows.append("note     the optional safety layer was ON in the replays")
    return "\n".join(rows)


def main(args: argparse.Namespace) -> int:
    loaded = load_scene(args.scene, args.overrides)
    for w in loaded.warnings:
        print(f"warning: {w}", file=sys.stderr)
    cfg = build_config(args, loaded.raw, loaded.scene.source)
    line = _ProgressLine(not args.quiet)
    try:
        result = learn_scene(loaded.scene, cfg, progress=line)
    except ValueError as e:
        line.close()
        raise SceneError(loaded.scene.source, "", str(e)) from None
    line.close()
    if args.out:
        try:
            result.save(args.out)
        except OSError as e:
            raise SceneError("--out", str(args.out), f"cannot write ({e.strerror or e})") from None
    if args.json:
        print(dumps(result.metrics))
    else:
        print(format_table(result.metrics, loaded.scene.source))
        if args.out:
            print(f"saved    {args.out}  (scene.toml, teacher/pbg/vfb.npz, models.npz, summary.json)")
    return 0
