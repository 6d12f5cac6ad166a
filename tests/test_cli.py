"""``uav-nav --help`` and every subcommand's ``--help`` print their usage and exit 0.

argparse expands ``%`` in help strings, so a stray percent sign in any help text breaks the
help of the whole command (it once did: "+-30 % in" read as a ``% i`` conversion).
"""

from __future__ import annotations

import pytest

from experiments.cli import COMMANDS, main


def _help(capsys: pytest.CaptureFixture[str], argv: list[str]) -> str:
    with pytest.raises(SystemExit) as stop:
        main(argv)
    assert stop.value.code == 0, f"uav-nav {' '.join(argv)} exited {stop.value.code}"
    return capsys.readouterr().out


def test_top_level_help_lists_every_command(capsys: pytest.CaptureFixture[str]) -> None:
    out = _help(capsys, ["--help"])
    assert out.startswith("usage: uav-nav")
    for name, (_, text) in COMMANDS.items():
        assert name in out
        # The help line as the user reads it: argparse's %% back to one %.
        assert text.replace("%%", "%").split()[0] in out


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_every_subcommand_prints_its_own_usage(
    capsys: pytest.CaptureFixture[str], name: str
) -> None:
    out = _help(capsys, [name, "--help"])
    assert f"usage: uav-nav {name}" in out
