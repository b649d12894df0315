"""The Python API: the command line's runs, sweeps and learning as functions and result objects.

In a notebook::

    import ispace_viz as iv

    scene = iv.load_scene("scenes/two_ellipses_passage.toml")
    run = iv.run(scene)                      # run.summary == `ispace-viz run SCENE --json`
    run.plot()                               # matplotlib Axes: room, zones, field lines, path
    hard = iv.run(scene.with_({"field.boundary_layer": 0.0}))   # = --set field.boundary_layer=0
    grid = iv.sweep(scene, grid=12, headings=4)                  # = `sweep --grid 12 --headings 4`
    fit = iv.learn("scenes/paper_fig9.toml", starts=8)           # = `learn … --starts 8`

The commands call these same functions (``ispace_viz.commands.run`` → :func:`run`, ``sweep`` →
:func:`sweep`'s parts, ``learn`` → :func:`learn_config` and :func:`learn_on`), so both report the
same numbers. Matplotlib and the learner are imported only when used.
"""

from ispace_viz.api.learning import LearnRun, learn, learn_config, learn_on
from ispace_viz.api.runs import RunResult, run
from ispace_viz.api.scenes import SceneFile, SceneLike, as_scene_file, load_scene
from ispace_viz.api.sweeps import MAP_KEYS, SweepResult, save_map, summarize_sweep, sweep

__all__ = ["LearnRun", "MAP_KEYS", "RunResult", "SceneFile", "SceneLike", "SweepResult", "as_scene_file",
           "learn", "learn_config", "learn_on", "load_scene", "run", "save_map", "summarize_sweep", "sweep"]
