"""Sub-commands of ``slip-gym``: one module per command, each with ``register(subparsers)``."""
