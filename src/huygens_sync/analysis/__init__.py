"""The paper's related systems (Secs. 3-4) and the synchronization prediction (Secs. 5-7)."""
