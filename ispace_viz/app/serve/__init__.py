"""Serving sessions: a viser server with one :class:`~ispace_viz.app.session.Session` every tab
shares (:func:`build_app`), or one per browser (:func:`build_classroom`, :class:`Classroom`).
"""

from ispace_viz.app.serve.classroom import Classroom as Classroom
from ispace_viz.app.serve.factory import build_app as build_app
from ispace_viz.app.serve.factory import build_classroom as build_classroom
