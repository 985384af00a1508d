"""Figures: the paper's Figs. 3-6 for any system, and simulated runs (matplotlib, imported lazily)."""
