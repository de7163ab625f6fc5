"""The built-in simulator: a physics world, the firmware's rules, and a connection.

``world`` (motion, collisions, odometry), ``raycast`` (wall geometry),
``sensors`` (IR and line sensors), ``robot`` (``SimRobot``: arming, e-stop,
watchdog) and ``connection`` (``SimConnection``, lockstep or real time).
See docs/robot-model.md.
"""
