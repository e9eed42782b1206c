"""``python -m infantroll`` behaves like ``infantroll``."""

from infantroll.cli import main

main()
