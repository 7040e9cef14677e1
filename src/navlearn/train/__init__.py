"""Training scripts, one per method, readable top to bottom (torch)."""
