import sys

from ispace_viz.cli import main

sys.exit(main())
