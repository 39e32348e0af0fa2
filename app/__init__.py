"""The top of the stack: what runs the whole product at once (`rosco demo`).

Nothing below imports it. The `rosco` command itself is rosco.cli, which finds every
sub-command, this one included, through the `rosco.commands` entry points in pyproject.toml.
"""
