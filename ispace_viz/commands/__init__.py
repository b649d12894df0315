"""Sub-commands of ``ispace-viz`` (see :mod:`ispace_viz.cli`)."""
