"""The neural global planner (the paper's Section III-C): input encoding, A* expert dataset,
CNN, training and rollout planning. Only the model, training and planner modules import torch."""

DEFAULT_BACKTRACK = 32
"""Steps a rollout may take back out of dead ends, by default (`planner` module docstring)."""
