"""`python -m services.perception`: the perception process of the launch set."""
import sys

from services.perception.service import main

sys.exit(main())
