"""ispace_viz benchmarks: ours against peers and limits, side by side in one run.

Run ``python -m benchmarks`` (full sizes, ~2–3 min) or ``python -m benchmarks --quick`` (small
sizes, CI); ``--json`` prints one object ``{"rows": [...], "machine": {...}, "versions": {...}}``.
"""
