"""One module per subcommand; each defines ``register(subparsers)`` that adds its parser and sets ``run``."""
