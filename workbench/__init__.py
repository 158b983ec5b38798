"""Slip workbench: staged, cached model selection for proprioceptive wheel-slip estimation."""

__version__ = "0.1.0"
