"""``python -m experiments.sweep``: the sweep's command line."""

from experiments.sweep.cli import main

if __name__ == "__main__":  # spawned workers import this module too, as __mp_main__
    raise SystemExit(main())
