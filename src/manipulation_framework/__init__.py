"""Manipulation framework: tell the robot what to do; it plans, moves and reports."""

__version__ = "0.1.0"
