"""Planar rover path geometry: planned arcs and slip-corrected paths (paper 002 sec. 4.2)."""
