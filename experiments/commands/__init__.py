"""Subcommands of the ``stigmergy`` command line, one module each (see :mod:`experiments.cli`)."""
