"""A sweep's records summed up: one row per group of runs, as a text table."""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np

from experiments._table import text_table
from experiments.episodes import ending
from experiments.sweep.spec import Run, SweepError

__all__ = ["format_summary", "group_summary"]


def _episode_counts(record: Mapping[str, Any]) -> tuple[int, int, int, int]:
    """A run's ``(episodes, successes, collisions, intrusions)``.

    An evaluation run is one episode, judged by ``experiments.episodes.ending``; a training
    run holds the counts of its evaluation episodes, each judged by the same rule when the
    run summed them up.
    """
    result = record["result"]
    if record["run"].get("kind") == "train":
        n = int(result.get("eval_episodes", 1))
        successes = round(float(result.get("success", 0.0)) * n)  # the rate is k / n
        return n, successes, int(result.get("collisions", 0)), int(result.get("intrusions", 0))
    e = ending(result)
    return 1, int(e.success), int(e.collision), int(e.intrusion)


def group_summary(
    records: Iterable[Mapping[str, Any]], group_by: Sequence[str] = ()
) -> list[dict[str, Any]]:
    """One row per distinct value of the ``group_by`` parameters, in first-seen order.

    ``success`` is the share of the group's episodes that reached the target, ``collisions``
    and ``intrusions`` count episodes (an evaluation run is one episode; a training run counts
    its evaluation's), as ``experiments.episodes.summary`` counts them.
    """
    groups: dict[tuple[Any, ...], list[Mapping[str, Any]]] = {}
    for rec in records:
        params = Run.from_dict(rec["run"]).params()
        for name in group_by:
            if name not in params:
                raise SweepError(f"cannot group by {name!r}; the runs have {sorted(params)}")
        key = tuple(json.dumps(params[name], sort_keys=True) for name in group_by)
        groups.setdefault(key, []).append(rec)
    rows = []
    for key, recs in groups.items():
        counts = [_episode_counts(r) for r in recs]
        episodes, successes, collisions, intrusions = (sum(c) for c in zip(*counts, strict=True))
        res = [r["result"] for r in recs]
        ok = [r for r, c in zip(res, counts, strict=True) if c[1] > 0]
        row: dict[str, Any] = {n: json.loads(v) for n, v in zip(group_by, key, strict=True)}
        row["runs"] = len(recs)
        row["success"] = successes / episodes if episodes else math.nan
        row["collisions"] = collisions
        row["intrusions"] = intrusions
        row["time_s"] = _mean([r.get("time_s", math.nan) for r in ok])
        row["ratio"] = _mean([r.get("ratio", math.nan) for r in ok])
        row["min_zone_m"] = min((r.get("min_zone_m", math.inf) for r in res), default=math.inf)
        row["min_sep_m"] = min((r.get("min_separation_m", math.inf) for r in res), default=math.inf)
        row["wall_s"] = float(sum(r["wall_s"] for r in recs))
        ends: dict[str, int] = {}
        for r in res:
            if "end" in r and r["end"] != "success":
                ends[r["end"]] = ends.get(r["end"], 0) + 1
        row["failures"] = ", ".join(f"{k} {v}" for k, v in sorted(ends.items())) or "-"
        rows.append(row)
    return rows


def _mean(values: Sequence[float]) -> float:
    finite = [v for v in values if v is not None and math.isfinite(v)]
    return float(np.mean(finite)) if finite else math.nan


def format_summary(rows: Sequence[Mapping[str, Any]]) -> str:
    """The grouped summary as a text table."""
    if not rows:
        return "(no runs)"
    fmt = {"success": "{:.0%}", "time_s": "{:.1f}", "ratio": "{:.3f}", "min_zone_m": "{:.2f}",
           "min_sep_m": "{:.2f}", "wall_s": "{:.0f}"}  # fmt: skip
    columns = [c for c in rows[0] if not (c in ("min_zone_m", "min_sep_m", "ratio") and all(
        not math.isfinite(r[c]) for r in rows))]  # fmt: skip
    text = [[fmt.get(c, "{}").format(r[c]) for c in columns] for r in rows]
    return text_table(columns, text)
