"""The command line, ``stewart`` (docs/cli.md). ``commands.py`` parses the arguments and runs
``list``, ``run``, ``report``, ``workspace``, ``linearize`` and ``sweep``; ``serve.py``,
``calibrate.py``, ``identify.py`` and ``cue.py`` hold the other subcommands. The command line
uses the API, the report and the figures; none of them imports it."""

from stewart.cli.commands import main

__all__ = ["main"]
