"""``python -m coupler`` is the ``coupler`` command (handy under ``mpirun``)."""
import sys

from .cli import main

sys.exit(main())
