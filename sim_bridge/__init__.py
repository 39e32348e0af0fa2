"""The simulated PR2 in a simulated home: the robot's hardware over LCM (PyBullet)."""
