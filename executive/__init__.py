"""The executive: behaviors as hierarchical state machines on `transitions`, run over LCM."""
