"""Plots of results: strip charts, X-Y plots, the oscilloscope, system-function families."""
