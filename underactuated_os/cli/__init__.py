"""The ``uos`` command line: every argument parser of the package lives in this package."""

from .main import main

__all__ = ["main"]
