"""Print the server-side slider → 50×50 arrows time (ms) for each given scene (JSON lines)."""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks.slider_timing import measure_slider_to_arrows  # noqa: E402
from ispace_viz.jsonout import dumps  # noqa: E402

if __name__ == "__main__":
    paths = sys.argv[1:] or [str(ROOT / "scenes" / "two_ellipses_passage.toml")]
    for p in paths:
        print(dumps(measure_slider_to_arrows(p)))
