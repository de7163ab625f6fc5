"""The robots we drive: one module per robot holds its facts and the agent settings its build needs.

``mr32`` is the MR32 of the paper (its SENSORS record, its profile: the models'
defaults); ``ciberrato`` is the CiberRato simulator's robot (lab units, motor
limit, cycle, IR cones).  The physics, protocols, emulators, lab reader and
connections read those facts from here, and a robot source (``runtime/source.py``)
brings its ``Robot``, so nothing dispatches on a profile's name.
"""
