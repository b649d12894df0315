"""The lab bench: the outcome map (Map), the A/B compare (a guest of the stage) and Export;
:class:`Lab` builds the three. The numbers behind them need no viser (:mod:`.outcome_map`,
:mod:`.compare`).
"""

from ispace_viz.app.lab.bench import Lab as Lab
from ispace_viz.app.lab.compare import COMPARE_PARAMS as COMPARE_PARAMS
from ispace_viz.app.lab.compare import run_line as run_line
from ispace_viz.app.lab.compare import scenes_ab as scenes_ab
from ispace_viz.app.lab.compare_panel import ComparePanel as ComparePanel
from ispace_viz.app.lab.export_panel import ExportPanel as ExportPanel
from ispace_viz.app.lab.map_panel import MapPanel as MapPanel
from ispace_viz.app.lab.outcome_map import OutcomeMap as OutcomeMap
from ispace_viz.app.lab.outcome_map import map_outcomes as map_outcomes
