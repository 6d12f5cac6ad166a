"""Experiments: paper reproduction, benchmarks, demos and the ``uav-nav`` command line."""
