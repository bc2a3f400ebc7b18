"""The progress bar of the programs ends clean (issue #19, terminal)."""

from __future__ import annotations

import io

from toolkit.cli.terminal import ProgressBar


class Terminal(io.StringIO):
    """A stderr that says it is a terminal."""

    def isatty(self) -> bool:
        return True


def terminal(monkeypatch) -> Terminal:
    """sys.stderr as a terminal, set inside the test (pytest's capture sets
    its own sys.stderr between a fixture's setup and the test's call)."""
    out = Terminal()
    monkeypatch.setattr("sys.stderr", out)
    return out


def test_short_run_prints_nothing(monkeypatch):
    """Before its delay the bar is not drawn, not even at 0 % (it was, with no
    newline, so the next line was glued to it)."""
    stderr = terminal(monkeypatch)
    with ProgressBar(2000, "simulating") as bar:
        bar.describe("ppsmc", 1e-3)
        bar.advance(2000, 1999)
    assert stderr.getvalue() == ""


def test_shown_bar_ends_at_its_count_and_a_newline(monkeypatch):
    stderr = terminal(monkeypatch)
    with ProgressBar(2000, "simulating", delay=0.0) as bar:
        bar.describe("ppsmc", 1e-3)
        bar.advance(1000, 999)
        bar.advance(1000, 1999)
    text = stderr.getvalue()
    assert text.endswith("\n"), repr(text)
    assert "ppsmc: 100%" in text.split("\r")[-1]
