"""One module per ``rps-rs`` subcommand.

Each module defines ``register(subparsers)``, which adds its parser (with a
``description`` that says what it reads and writes, and in which units) and
sets ``func`` to a function ``run(args) -> int``. Add new commands to
``COMMANDS`` below.
"""

from . import animate, emission, info, locate, map, orbit, paper, sweep, sweep_summary, table, track

COMMANDS = [info, orbit, emission, locate, map, track, paper, table, sweep, animate, sweep_summary]
