"""Command-line checks the experiments share: lists, counts, output paths, NAME=VALUE settings.

A bad value must stop a command before it flies or trains anything, with argparse's exit
status 2 and a message naming the option, the value and what is allowed (never a traceback
from the first write, after the work is done).
"""

from __future__ import annotations

import argparse
import contextlib
import errno
import math
import os
import tempfile
from collections.abc import Callable, Collection, Sequence
from pathlib import Path
from typing import Any, TypeVar

import yaml

__all__ = [
    "check_count",
    "check_output_dir",
    "check_output_file",
    "comma_list",
    "name_in",
    "name_value",
    "nested_settings",
    "number_in",
]

T = TypeVar("T")


def comma_list(item: Callable[[str], T], what: str) -> Callable[[str], list[T]]:
    """An argparse ``type``: a non-empty comma-separated list, each item read by ``item``.

    An empty list (``""`` or ``","``) and empty items (``"a,,b"``) are refused: a study over
    nothing would print an empty table and exit 0. So is an item given twice (``"0,5,5"``): it
    would be flown and counted twice.
    """

    def parse(text: str) -> list[T]:
        parts = [p.strip() for p in text.split(",")]
        if not any(parts):
            raise argparse.ArgumentTypeError(f"expected a comma-separated list of {what}, got "
                                             f"{text!r} (an empty list)")  # fmt: skip
        if not all(parts):
            raise argparse.ArgumentTypeError(
                f"expected a comma-separated list of {what}, got {text!r} (an empty item)"
            )
        values = [item(p) for p in parts]
        twice = [v for i, v in enumerate(values) if v in values[:i]]
        if twice:
            raise argparse.ArgumentTypeError(
                f"expected a comma-separated list of {what}, got {text!r} ({twice[0]!r} twice)"
            )
        return values

    return parse


def number_in(
    lo: float, hi: float, unit: str = "", *, open_lo: bool = False, noun: str = "a number"
) -> Callable[[str], float]:
    """An argparse ``type`` or list item: a number in ``[lo, hi]`` (``(lo, hi]`` with ``open_lo``).

    ``noun`` words it in the message (``"numbers"`` for a list's items).
    """
    left = "(" if open_lo else "["
    allowed = f"{noun} in {left}{lo:g}, {hi:g}]{' ' + unit if unit else ''}"

    def parse(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {allowed}, got {text!r}") from None
        if not (math.isfinite(v) and (v > lo if open_lo else v >= lo) and v <= hi):
            raise argparse.ArgumentTypeError(f"expected {allowed}, got {text!r}")
        return v

    return parse


def name_in(choices: Collection[str], what: str) -> Callable[[str], str]:
    """An item reader: one of ``choices``."""

    def parse(text: str) -> str:
        if text not in choices:
            raise argparse.ArgumentTypeError(f"unknown {what} {text!r}; use {sorted(choices)}")
        return text

    return parse


def name_value(text: str) -> tuple[str, Any]:
    """An argparse ``type``: ``NAME=VALUE``, the value read as YAML.

    ``3``, ``0.5``, ``velocity``, ``[1, 2]``, ``{a: 1}`` and ``null`` are what they look like.
    """
    name, sep, value = text.partition("=")
    if not sep or not name:
        raise argparse.ArgumentTypeError(f"expected NAME=VALUE, got {text!r}")
    try:
        return name, yaml.safe_load(value)
    except yaml.YAMLError:
        raise argparse.ArgumentTypeError(f"bad value in {text!r}") from None


def nested_settings(
    pairs: Sequence[tuple[str, Any]], heads: Sequence[str], option: str = "--set"
) -> dict[str, dict[str, Any]]:
    """``HEAD.NAME=VALUE`` pairs (read by :func:`name_value`) by head, a later pair winning.

    ``[("env_kwargs.density", "dense")]`` gives ``{"env_kwargs": {"density": "dense"}}``.

    Raises:
        ValueError: A name whose head is not one of ``heads``, or without a ``.NAME``.
    """
    out: dict[str, dict[str, Any]] = {}
    for name, value in pairs:
        head, _, sub = name.partition(".")
        if head not in heads or not sub:
            allowed = [f"{h}.NAME" for h in heads]
            words = " or ".join([", ".join(allowed[:-1]), allowed[-1]] if len(allowed) > 1
                                else allowed)  # fmt: skip
            raise ValueError(f"{option} {name!r}: use {words}")
        out.setdefault(head, {})[sub] = value
    return out


class _UniqueKeyLoader(yaml.SafeLoader):
    """YAML's safe loader, refusing a key written twice in one mapping.

    YAML would keep the last silently. Keys merged in with ``<<:`` may still be overridden, as
    YAML means them to be.
    """

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> Any:
        seen: dict[Any, Any] = {}
        for key_node, _ in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":
                continue
            key = self.construct_object(key_node, deep=True)
            try:
                earlier = seen.get(key)
            except TypeError:  # an unhashable key: YAML's own error follows
                continue
            if earlier is not None:
                raise yaml.constructor.ConstructorError(
                    "while reading a mapping", node.start_mark,
                    f"found the key {key!r} again (first on line {earlier.line + 1})",
                    key_node.start_mark,
                )  # fmt: skip
            seen[key] = key_node.start_mark
        return super().construct_mapping(node, deep=deep)


def read_yaml(path: Path, what: str) -> Any:
    """The document in a YAML (or JSON) file, or a ``ValueError`` naming the ``what`` file.

    Missing, unreadable and malformed files each get their own message, with the path; so does
    a mapping that writes one key twice.
    """
    try:
        return yaml.load(Path(path).read_text(encoding="utf-8"), Loader=_UniqueKeyLoader)
    except FileNotFoundError:
        raise ValueError(f"no {what} file {str(path)!r}") from None
    except (OSError, UnicodeDecodeError) as err:
        raise ValueError(f"cannot read {what} file {str(path)!r}: {err}") from None
    except yaml.YAMLError as err:
        raise ValueError(f"malformed {what} file {str(path)!r}: {err}") from None


def check_count(parser: argparse.ArgumentParser, option: str, value: int | None) -> None:
    """``value`` (an int argparse read) is a positive count, or ``None`` (not given)."""
    if value is not None and value < 1:
        parser.error(f"{option} must be a positive count, got {value}")


def _first_existing(path: Path) -> Path:
    for p in (path, *path.parents):
        if p.exists():
            return p
    return Path(".")


def _probe_file(parser: argparse.ArgumentParser, option: str, path: Path) -> None:
    """Open ``path`` for writing for real, or refuse it by name.

    ``os.access`` says yes to root everywhere, and ``/proc`` or ``/sys`` refuse only the write
    itself (after the work is done). An existing file is opened for append (nothing is
    truncated or written); a new one is created and removed again.
    """
    try:
        if path.exists():
            # O_NONBLOCK: a FIFO without a reader fails (ENXIO) instead of hanging.
            fd = os.open(path, os.O_WRONLY | os.O_APPEND | getattr(os, "O_NONBLOCK", 0))
            os.close(fd)
            return
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
    except FileExistsError:  # a dangling symlink: the write will follow it
        return
    except OSError as err:
        if err.errno == errno.ENXIO:  # a FIFO with no reader yet
            return
        what = "cannot write it" if path.exists() else (
            f"cannot create a file in directory {str(path.parent)!r}")  # fmt: skip
        parser.error(f"{option} {str(path)!r}: {what} ({err.strerror or err})")
    os.close(fd)
    with contextlib.suppress(OSError):
        path.unlink()


def check_output_file(
    parser: argparse.ArgumentParser, option: str, path: Path | None, *, make_parent: bool = False
) -> None:
    """``path`` can be written as a file: its directory exists and it is not a directory.

    With ``make_parent`` its directory may be missing, as long as it can be made (the command
    makes it before it writes). The write is tried for real (see :func:`_probe_file`).
    """
    if path is None:
        return
    if path.is_dir():
        parser.error(f"{option} {str(path)!r} is a directory; give a file name")
    parent = path.parent
    if not parent.is_dir():
        found = _first_existing(parent)
        if make_parent and found.is_dir():
            _probe_dir(parser, option, path, found)
            return
        if make_parent and found != parent:
            parser.error(f"{option} {str(path)!r}: directory {str(parent)!r} lies under "
                         f"{str(found)!r}, a file")  # fmt: skip
        what = "is a file" if parent.exists() else "does not exist"
        parser.error(f"{option} {str(path)!r}: directory {str(parent)!r} {what}")
    if not os.access(parent, os.W_OK):
        parser.error(f"{option} {str(path)!r}: directory {str(parent)!r} is not writable")
    _probe_file(parser, option, path)


def _probe_dir(parser: argparse.ArgumentParser, option: str, shown: Path, found: Path) -> None:
    """Make a directory in ``found`` and remove it, or refuse ``shown`` by name.

    ``os.access`` says yes to root everywhere, and ``/proc`` or ``/sys`` refuse only the write
    itself.
    """
    if not os.access(found, os.W_OK):
        parser.error(f"{option} {str(shown)!r}: directory {str(found)!r} is not writable")
    try:
        probe = tempfile.mkdtemp(prefix=".uav-nav-probe-", dir=found)
    except OSError as err:
        parser.error(f"{option} {str(shown)!r}: cannot write in directory {str(found)!r} "
                     f"({err.strerror or err})")  # fmt: skip
    with contextlib.suppress(OSError):
        os.rmdir(probe)


def check_output_dir(parser: argparse.ArgumentParser, option: str, path: Path | None) -> None:
    """``path`` is a directory or can be made one: no file stands on it or on its way.

    The nearest existing directory is tried for real (see :func:`_probe_dir`).
    """
    if path is None:
        return
    found = _first_existing(path)
    if not found.is_dir():
        where = "is a file" if found == path else f"lies under {str(found)!r}, a file"
        parser.error(f"{option} {str(path)!r} {where}; give a directory")
    _probe_dir(parser, option, path, found)
