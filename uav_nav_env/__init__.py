"""uav-nav-env: Gymnasium environments for autonomous multirotor navigation on PyBullet."""

__version__ = "0.1.0"
