"""Policies acting on uav-nav-env observations; the paper's rule-based baseline lives here.

``CognitionPolicy`` reads observations only, through ``policies.observation``; its behaviours
live one per module (``space_awareness``, ``waypoints``).
"""

from policies.cognition import CognitionPolicy

__all__ = ["CognitionPolicy"]
