"""Driving the robot of the CiberRato simulator (University of Aveiro) over its UDP protocol.

``protocol`` is the wire format, ``client`` the robot's side, ``emulator`` a
compatible simulator of our own (with ``physics`` and ``scoring``) for tests
and CI, which cannot use the GPL simulator itself.
"""
