"""Figures (matplotlib). Nothing in the physics or control modules imports this package."""
