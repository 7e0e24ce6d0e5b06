"""Whole jobs a command runs: the monitor over a log and the parameter sweep."""
