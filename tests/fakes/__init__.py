"""Fakes at the lowest seam that still runs real code."""
