"""Learn & replay, a guest of the stage: learning in the GUI (:class:`LearnPanel`), encounter
replays (:class:`EncounterPanel`), the side-by-side rooms (:class:`ReplayView`) and the
numbers behind them (no viser: :mod:`.data`, :mod:`.encounter_data`, :mod:`.folders`).
"""

from ispace_viz.app.replay.controller import ReplayController as ReplayController
from ispace_viz.app.replay.data import RUNS as RUNS
from ispace_viz.app.replay.data import ReplayRuns as ReplayRuns
from ispace_viz.app.replay.data import pose_at as pose_at
from ispace_viz.app.replay.data import scene_fingerprint as scene_fingerprint
from ispace_viz.app.replay.encounter_data import EncounterRuns as EncounterRuns
from ispace_viz.app.replay.encounter_panel import EncounterPanel as EncounterPanel
from ispace_viz.app.replay.folders import load_replay as load_replay
from ispace_viz.app.replay.learn_panel import LearnPanel as LearnPanel
from ispace_viz.app.replay.view import ReplayView as ReplayView
