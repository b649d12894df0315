"""The viser sandbox (the only package that imports viser), one folder per feature.

- :mod:`~ispace_viz.app.session` — one session: the live sandbox and its features, built in one place.
- :mod:`~ispace_viz.app.stage` — what the room shows (live, replay or compare).
- ``live/`` the live sandbox · ``panels/`` its GUI folders · ``walkers/`` its walkers ·
  ``replay/`` Learn & replay · ``lab/`` map, compare, export · ``serve/`` servers and classrooms ·
  ``draw/`` what is drawn · ``support/`` the gate, the jobs toolkit, controls, paths.

docs/architecture.md says who may import whom. Nothing is imported here: the CLI's parser imports
:mod:`ispace_viz.app.support.paths` without viser.
"""
