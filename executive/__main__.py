"""`python -m executive`: the executive process of the launch set."""
from executive.service import main

main()
