"""Further subcommands of the ``swarmtopo`` CLI, one module each with ``register(subparsers)``.

Each handler only parses arguments and calls the library; errors are mapped to exit codes by
:func:`swarmtopo.cli.main`.
"""
