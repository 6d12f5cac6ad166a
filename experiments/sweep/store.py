"""The results file of a sweep: JSON lines, one record per finished run, keyed by the run.

A sweep started again skips the runs its file already holds; a last line cut short by a kill
is dropped, so an interrupted sweep finishes only what is missing.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from experiments.sweep.spec import SweepError

__all__ = ["ResultsFile"]


class ResultsFile:
    """A JSON-lines file of records, one per finished run, appended as runs finish."""

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        if not self.path.parent.is_dir():
            raise SweepError(f"directory {str(self.path.parent)!r} does not exist")
        if self.path.is_dir():
            raise SweepError(f"results file {str(self.path)!r} is a directory; give a file name")

    def load(self) -> dict[str, dict[str, Any]]:
        """The records already there, by key; a last line cut short by a kill is dropped."""
        if not self.path.exists():
            return {}
        raw = self.path.read_bytes()
        done: dict[str, dict[str, Any]] = {}
        lines = raw.splitlines(keepends=True)
        keep = 0
        for line in lines:
            if not line.endswith(b"\n"):
                # A record cut short by a kill: dropped (the file then ends at the last whole
                # record). Anything else is some other file, not to be cut.
                if not line.lstrip().startswith(b"{"):
                    raise SweepError(
                        f"{str(self.path)!r} is not a sweep results file (line {keep + 1})"
                    )
                try:  # whole JSON that is no record is some other file's, not a cut record
                    whole = json.loads(line)
                except json.JSONDecodeError:
                    break
                if not (isinstance(whole, dict) and "key" in whole and "result" in whole):
                    raise SweepError(f"{str(self.path)!r} line {keep + 1} is not a sweep record")
                break  # a record whose newline the kill took: dropped, and run again
            try:
                record = json.loads(line)
            except json.JSONDecodeError:
                raise SweepError(
                    f"{str(self.path)!r} is not a sweep results file (line {keep + 1})"
                ) from None
            if not isinstance(record, dict) or "key" not in record or "result" not in record:
                raise SweepError(f"{str(self.path)!r} line {keep + 1} is not a sweep record")
            done[record["key"]] = record
            keep += 1
        good = sum(len(x) for x in lines[:keep])
        if good != len(raw):
            with self.path.open("r+b") as fh:
                fh.truncate(good)
        return done

    def append(self, record: Mapping[str, Any]) -> None:
        """Add one record as one line (one write, flushed)."""
        line = json.dumps(record, sort_keys=True, allow_nan=True) + "\n"
        with self.path.open("a", encoding="utf-8") as fh:
            fh.write(line)
            fh.flush()
            os.fsync(fh.fileno())
