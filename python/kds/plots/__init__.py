"""Figures of kds results (matplotlib; every function returns a Figure and never calls pyplot)."""
