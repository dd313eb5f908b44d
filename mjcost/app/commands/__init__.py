"""Subcommands of the ``mjcost`` command line, one module each."""
