"""Simulator: differential-drive robot, 2D lidar, worlds with unmapped obstacles, scenarios,
the closed-loop episode runner and the Gymnasium environment."""
