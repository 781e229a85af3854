import sys

from .cli import main, make_parser
from .research.processes import add_workers_option
from .research.sweep import add_sweep_command
from .cli_sketch import add_draw_strokes_command


def extend(commands) -> None:
    """What only the engine's own command line has (the Blender layer's, which reuses `make_parser`, does
    not): `sweep`, and `learn --workers`; both fork worker processes, which Blender's process must not.
    And `draw-strokes` (the Blender layer draws a scene's strokes with its own `draw --strokes-from`)."""
    add_sweep_command(commands)
    add_draw_strokes_command(commands)
    add_workers_option(commands.choices["learn"])


sys.exit(main(parser=make_parser(extend=extend)))
