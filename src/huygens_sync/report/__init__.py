"""Reports: the paper's tables beside their recomputation."""
