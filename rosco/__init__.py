"""The backbone every ROSCo-LCM process stands on.

`rosco.bus` (one LCM connection per process), `rosco.clock` (sim or wall
time), `rosco.actions` (ROS 1-style actions over LCM), `rosco.channels` (the
registry of every channel), `rosco.launch` (the process-set launcher) and the
`rosco` command line.
"""
