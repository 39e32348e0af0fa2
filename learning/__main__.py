"""`python -m learning`: the learner process of the launch set."""
import sys

from learning.service import main

sys.exit(main())
