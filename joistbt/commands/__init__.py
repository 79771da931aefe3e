"""One module per ``joistbt`` subcommand; each exposes ``register(subparsers)``."""
