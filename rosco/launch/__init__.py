"""The process-set launcher: `rosco launch`, `rosco ps`, and `launched()` for code and tests.

`config` reads and checks launch files, `runner` supervises a set, `status` listens to
launchers on the bus, `handle` runs a set as a subprocess, `cli` holds the commands.
"""
