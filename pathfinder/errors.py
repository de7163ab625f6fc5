"""Errors that the CLI turns into exit status 2 with a one-line message."""

from __future__ import annotations


class UsageError(Exception):
    """Bad command-line input discovered after parsing."""
