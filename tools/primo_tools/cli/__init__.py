"""The ``primo`` command line (console script ``primo``; entry point
:func:`primo_tools.cli.main.main`)."""
