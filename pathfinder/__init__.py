"""Pathfinder: a runtime, simulator and dashboard for Path Finder competition robots."""

__version__ = "0.1.0"
