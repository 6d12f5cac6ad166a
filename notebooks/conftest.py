"""The test-suite runs the notebooks (nbmake) on their small settings."""

import os

os.environ.setdefault("UAV_NAV_NOTEBOOK_QUICK", "1")
