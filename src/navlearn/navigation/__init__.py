"""The navigation loop over any global and local planner (see `navigator`)."""

from navlearn.navigation.navigator import GoalDecision, Navigator, NavigatorConfig, Situation, Step

__all__ = ["GoalDecision", "Navigator", "NavigatorConfig", "Situation", "Step"]
