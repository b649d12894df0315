"""The live sandbox among walkers (paper Fig 4): their controllers and learned habits
(:class:`LiveWalkers`) and the Walkers folder (:class:`WalkersPanel`).
"""

from ispace_viz.app.walkers.live import MEMO as MEMO
from ispace_viz.app.walkers.live import HabitMemo as HabitMemo
from ispace_viz.app.walkers.live import LiveWalkers as LiveWalkers
from ispace_viz.app.walkers.live import WalkerCopy as WalkerCopy
from ispace_viz.app.walkers.live import status_lines as status_lines
from ispace_viz.app.walkers.panel import WalkersPanel as WalkersPanel
