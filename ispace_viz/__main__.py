import sys

from ispace_viz.cli import entry

sys.exit(entry())
