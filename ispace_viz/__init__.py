"""ispace_viz: sliding-mode navigation in an Intelligent Space (Szabó, Korondi, Drăgan, Hashimoto).

Layers: :mod:`ispace_viz.core` (pure numeric maths: fields, controller, robot, runs),
:mod:`ispace_viz.learn` (range scans, PBG/VFB learning), :mod:`ispace_viz.app` (the viser sandbox),
:mod:`ispace_viz.cli` (the ``ispace-viz`` command).
"""

__version__ = "0.1.0"
