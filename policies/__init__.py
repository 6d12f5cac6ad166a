"""Policies acting on uav-nav-env observations; the paper's rule-based baseline lives here."""
