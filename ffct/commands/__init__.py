"""Subcommands of the ``ffct`` command, one module each (see :mod:`ffct.cli`)."""
