"""The conventional DWA: window -> 63-candidate lattice -> rollouts -> critics -> selector."""

from navlearn.control.dwa.planner import DWAConfig, DWACycle, DWAPlanner

__all__ = ["DWACycle", "DWAConfig", "DWAPlanner"]
