"""Test doubles and harnesses that the tests, the benchmarks and users tuning behaviours share.

``mock`` is a scripted robot connection (as httpx's MockTransport is);
``ciberrato_runs`` runs the whole agent against a CiberRato simulator (our
emulator or a real one).  Nothing in the package's own code paths imports them.
"""
