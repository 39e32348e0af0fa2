"""`python -m rosco.launch launch|ps ...`: the launcher without the rest of the `rosco` CLI."""
import sys

from rosco.launch.cli import main

sys.exit(main())
