"""Plots (matplotlib PNGs) and the interactive HTML report (plotly)."""
