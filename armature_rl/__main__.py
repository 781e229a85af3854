import sys

from .cli import main, make_parser
from .sweep import add_sweep_command

# The engine's own command line has `sweep` (the Blender layer's, which reuses `make_parser`, does not:
# a sweep forks worker processes, for research outside Blender).
sys.exit(main(parser=make_parser(extend=add_sweep_command)))
