"""What ``ispace-viz serve`` loads before its URL: the sandbox, not the heavy libraries it does not need yet.

A property of the start-up (issue 23), not a timing: a subprocess runs the real ``serve`` command on
the default scene up to its URL line, then lists the modules it has imported. matplotlib (figures),
Dask (studies), numba (the compiled kernels: warmed in the background after the URL), scipy and
trimesh (nothing the sandbox draws needs them), IR-SIM (a benchmark peer) and the figure modules
must not be among them.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from tests.conftest import ROOT

#: Run the serve command as ``ispace-viz`` does, but end right after it printed its URL.
_SERVE_TO_URL = r"""
import json, sys
import ispace_viz.commands.serve as serve
seen = {}
def until_url(stop):  # replaces "serve until Ctrl-C": the URL line is out, the loop has started
    seen["modules"] = sorted(sys.modules)
    stop()
    return 0
serve._serve_until_interrupted = until_url
import ispace_viz.app.serve.warm as warm
warm.WARM_DELAY_S = 60.0  # the background warm-up must not race the listing (stop() cancels it)
from ispace_viz.cli import main
code = main(["serve", "--port", "0"])
print("MODULES " + json.dumps(seen["modules"]), flush=True)
sys.exit(code)
"""

#: The figures' registry (``ispace_viz.figures``, names only) is the CLI's; a figure module is not.
HEAVY = ("matplotlib", "dask", "distributed", "numba", "scipy", "trimesh", "irsim", "ispace_viz.figures.base")


@pytest.mark.slow
def test_serve_reaches_its_url_without_the_heavy_libraries():
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    out = subprocess.run([sys.executable, "-c", _SERVE_TO_URL], capture_output=True, text=True, timeout=120,
                         cwd=str(ROOT), env=env)
    assert out.returncode == 0, out.stderr[-2000:]
    assert "ispace-viz sandbox: http://" in out.stdout
    modules = json.loads(next(line for line in out.stdout.splitlines() if line.startswith("MODULES "))[8:])
    assert "viser" in modules and "ispace_viz.app.session" in modules  # it did build the sandbox
    loaded = sorted(m for m in modules if m.split(".")[0] in HEAVY or any(m.startswith(h + ".") or m == h
                                                                          for h in HEAVY))
    assert loaded == [], f"start-up imported {loaded[:10]}"
