"""Studies: scene families × parameter grids × start sweeps, in process or on Dask.

- :mod:`~ispace_viz.study.spec` — study files (TOML) → :class:`Study` (``load_study``).
- :mod:`~ispace_viz.study.family` — the seeded random-room generator (``family_scene``).
- :mod:`~ispace_viz.study.tasks` — one task per (scene, parameter set): ``study_tasks``, ``run_task``.
- :mod:`~ispace_viz.study.runner` — ``run_study`` (in process, embedded LocalCluster, or an
  existing Dask cluster) and ``aggregate`` (the rows).
- :mod:`~ispace_viz.study.output` — rows to CSV / Parquet, the outcome-share figure.

Dask is imported only when a Dask scheduler runs the study.
"""

from ispace_viz.study.runner import StudyResult, aggregate, run_study
from ispace_viz.study.spec import Study, load_study, loads_study
from ispace_viz.study.tasks import StudyTasks, Task, TaskResult, run_task, study_tasks

__all__ = ["Study", "StudyResult", "StudyTasks", "Task", "TaskResult", "aggregate", "load_study", "loads_study",
           "run_study", "run_task", "study_tasks"]
