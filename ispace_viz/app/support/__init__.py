"""Helpers every feature uses, none of them viser at import (the CLI's parser imports
:mod:`~ispace_viz.app.support.paths`): the input gate, one traceback per distinct error,
muted GUI writes, the jobs toolkit (every worker thread starts there), the one parameter type
and the paths on the server.
"""

from ispace_viz.app.support.controls import Control as Control
from ispace_viz.app.support.errors import ErrorOnce as ErrorOnce
from ispace_viz.app.support.errors import one_line as one_line
from ispace_viz.app.support.gate import GuiGate as GuiGate
from ispace_viz.app.support.gate import Verdict as Verdict
from ispace_viz.app.support.gate import choice as choice
from ispace_viz.app.support.gate import flag as flag
from ispace_viz.app.support.gate import number as number
from ispace_viz.app.support.gate import upload_size as upload_size
from ispace_viz.app.support.jobs import Coalescer as Coalescer
from ispace_viz.app.support.jobs import Job as Job
from ispace_viz.app.support.jobs import NewestOnly as NewestOnly
from ispace_viz.app.support.jobs import RealTimeClock as RealTimeClock
from ispace_viz.app.support.loops import Loop as Loop
from ispace_viz.app.support.loops import SharedLoop as SharedLoop
from ispace_viz.app.support.muting import Mute as Mute
from ispace_viz.app.support.paths import DEFAULT_MAX_CLIENTS as DEFAULT_MAX_CLIENTS
from ispace_viz.app.support.paths import DEFAULT_SCENE as DEFAULT_SCENE
from ispace_viz.app.support.paths import find_scenes_dir as find_scenes_dir
from ispace_viz.app.support.paths import replay_dir as replay_dir
from ispace_viz.app.support.upload_watch import watch_uploads as watch_uploads
