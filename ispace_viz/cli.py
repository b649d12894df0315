"""``ispace-viz`` command line: one sub-command per module in :mod:`ispace_viz.commands`.

Sub-commands are imported lazily, so a headless ``run`` never imports viser. With no
sub-command, ``ispace-viz`` serves the sandbox on the default scene.
"""

from __future__ import annotations

import argparse
import gc
import importlib
import os
import sys

from ispace_viz.scene import SceneError

#: Exit status when stdout's reader went away (128 + SIGPIPE, what a shell reports for `yes | head`).
BROKEN_PIPE_EXIT = 141

#: name → module; each module has ``HELP``, ``add_arguments(parser)`` and ``main(args) -> int``.
COMMANDS: dict[str, str] = {
    "serve": "ispace_viz.commands.serve",
    "run": "ispace_viz.commands.run",
    "check": "ispace_viz.commands.check",
    "learn": "ispace_viz.commands.learn",
    "sweep": "ispace_viz.commands.sweep",
    "encounter": "ispace_viz.commands.encounter",
    "study": "ispace_viz.commands.study",
    "figures": "ispace_viz.commands.figures",
}


def _available() -> dict[str, object]:
    mods = {}
    for name, path in COMMANDS.items():
        try:
            mods[name] = importlib.import_module(path)
        except ModuleNotFoundError as e:
            if e.name != path:
                raise
    return mods


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="ispace-viz",
        description="Sliding-mode navigation in an Intelligent Space: sandbox, headless runs, learning.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, mod in _available().items():
        p = sub.add_parser(name, help=mod.HELP, description=mod.HELP)
        mod.add_arguments(p)
        p.set_defaults(_main=mod.main)
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    if not argv or (argv[0].startswith("-") and argv[0] not in ("-h", "--help")):
        if "serve" in _available():
            argv = ["serve", *argv]
    args = parser.parse_args(argv)
    if not getattr(args, "_main", None):
        parser.print_help()
        return 2
    try:
        code = int(args._main(args) or 0)
        sys.stdout.flush()  # a closed pipe shows here, not in the interpreter's exit
        return code
    except SceneError as e:
        for problem in e.problems:  # a scene file's every problem, one line each (as `check` prints them)
            print(f"error: {problem}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:
        # `ispace-viz run SCENE | head`: the reader left; stop quietly, as a killed-by-SIGPIPE tool does
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())  # the final flush at exit must not raise again
        return BROKEN_PIPE_EXIT


def entry() -> int:
    """The process's entry (the ``ispace-viz`` script, ``python -m ispace_viz``): :func:`main`, then
    :func:`gc.freeze` before the interpreter's exit. Whatever is alive then is freed by the exit
    anyway; frozen, the exit's last garbage collections skip it — with numba's kernels loaded (a
    run, a sweep, a study's workers) those took ~0.35 s of every command's exit (docs/bench.md
    "Exits"). Not in :func:`main`, which tests and the API call in a process that goes on."""
    code = main()
    gc.freeze()
    return code


if __name__ == "__main__":
    sys.exit(entry())
