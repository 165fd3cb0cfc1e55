"""One module per ``coupler`` sub-command; each defines ``register(subparsers)``."""
