"""The live sandbox: one simulation in real time. Its state without viser (:class:`LiveState`,
:class:`PlayState`, the field cache, the status text) apart from what maps it onto handles
(:class:`LiveView`, :class:`Gizmos`, :class:`Pusher`); :class:`LiveSandbox` wires them.
"""

from ispace_viz.app.live.field_cache import SHARED as SHARED
from ispace_viz.app.live.field_cache import FieldCache as FieldCache
from ispace_viz.app.live.field_cache import field_key as field_key
from ispace_viz.app.live.gizmos import Gizmos as Gizmos
from ispace_viz.app.live.play_state import Phase as Phase
from ispace_viz.app.live.play_state import PlayState as PlayState
from ispace_viz.app.live.push import Pusher as Pusher
from ispace_viz.app.live.sandbox import LiveSandbox as LiveSandbox
from ispace_viz.app.live.state import LOOP_DELAY_S as LOOP_DELAY_S
from ispace_viz.app.live.state import Changed as Changed
from ispace_viz.app.live.state import LiveState as LiveState
from ispace_viz.app.live.status import LiveCopy as LiveCopy
from ispace_viz.app.live.status import Snapshot as Snapshot
from ispace_viz.app.live.status import format_status as format_status
from ispace_viz.app.live.status import take_snapshot as take_snapshot
from ispace_viz.app.live.view import LiveView as LiveView
