"""Every measured number in docs/ is tied to the command that gives it, and still is.

``tests/programs/test_readme.py`` re-runs the README's commands; this module does the
same for ``docs/*.md`` (the convention is in docs/testing.md, "Numbers in
the docs"). A block of a page (a paragraph, a list, a table, a fenced
``text`` block: the lines up to the next blank line, or to the closing
fence) is tied by HTML comments right before it:

- ``<!-- check: COMMAND | OPTIONS -->``: COMMAND runs in a temporary folder
  (``examples/``, ``urdf/``, ``benchmarks/``, ``docs/``, ``tests/`` and
  ``pyproject.toml`` linked, so ``out/...`` lands there, never in the
  checkout) and every measured number of the block must be one of the
  numbers it prints (stdout and stderr), equal to the page's rounding, or
  within ``within X%``. Options: ``within X%``, ``in order`` (the block's
  numbers appear in the output in the block's order), ``slow`` (the check
  runs with ``pytest -m slow``), ``timing`` (the command must run; its
  numbers are timings, stated as ratios or ranges, and are not compared),
  ``ratio`` (timing ratios: compared, within the stated tolerance, when the
  checker runs in one process, ``-n 0``; only run under pytest-xdist, whose
  workers load the machine and each other).
- ``<!-- test: tests/FILE.py::NAME ... -->``: the numbers are computed and
  asserted by those tests (the suite runs them): each measured number of
  the block must be a literal of their code (docstrings are not read).
- ``<!-- given: REASON -->``: the block's numbers are not measured (a
  paper's values, a citation, a default of the code, a record of a past run
  that names its commit); ``<!-- given N1, N2: REASON -->`` exempts only
  those numbers of the block.

A measured number is one with a decimal point or an exponent, or an
integer of three digits or more (not a year 1950-2049), outside inline
code, links and HTML comments, and not a section number (§3.1); untied
fenced blocks other than ``text`` are commands or code and are not read.
Small integers (counts, sizes, row labels) are not measured numbers to
this checker. Numbers compare by magnitude (a hyphen cannot be told from
a minus sign in prose).
"""

from __future__ import annotations

import ast
import math
import os
import re
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
DOCS = ROOT / "docs"

#: Pages whose numbers are not all tied yet, and how many are not (issue #27,
#: item 8). The test of such a page is an expected failure until its count
#: reaches 0 (strict: a page that becomes fully tied must leave this table).
#: ``python tests/docs/test_docs_numbers.py [PAGE...]`` prints the current counts
#: (and the untied numbers of the pages named).
PENDING: dict[str, int] = {}

#: Where the number tokens of a page are: digits, an optional decimal part
#: and exponent, thousands separated by commas; not inside a word (q1, C2,
#: 244bf47), a version (3.8.1) or a path.
DOC_NUMBER = re.compile(
    r"(?<![\w.\-/#:§])(?<!§ )[-−]?(?:\d{1,3}(?:,\d{3})+(?![\d])|\d+)(?:\.\d+)?"
    r"(?:[eE][-+−]?\d+)?(?![\w]|\.\d)"
)
OUTPUT_NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")
MARKER = re.compile(r"<!--\s*(check|given|test)\b(.*?)-->", re.S)
FENCE = re.compile(r"^\s*```")


@dataclass(frozen=True)
class Check:
    """One ``check:`` tie: the command and how its numbers compare."""

    command: str
    within: float = 0.0
    ordered: bool = False
    slow: bool = False
    timing: bool = False
    ratio: bool = False


@dataclass
class Block:
    """A block of a page, the ties right before it and its measured numbers."""

    page: str
    line: int
    text: str
    checks: list[Check] = field(default_factory=list)
    tests: list[str] = field(default_factory=list)
    given: str | None = None
    given_numbers: set[str] = field(default_factory=set)
    numbers: list[str] = field(default_factory=list)


def parse_check(body: str, where: str) -> Check:
    """The :class:`Check` of a marker's body ``: COMMAND | OPTIONS``."""
    if not body.startswith(":"):
        raise ValueError(f"{where}: write <!-- check: COMMAND | OPTIONS -->")
    command, *options = [part.strip() for part in body[1:].split(" | ")]
    kwargs: dict[str, object] = {}
    for option in options:
        if match := re.fullmatch(r"within ([\d.]+) ?%", option):
            kwargs["within"] = float(match.group(1)) / 100
        elif option in ("in order", "slow", "timing", "ratio"):
            kwargs[{"in order": "ordered"}.get(option, option)] = True
        else:
            raise ValueError(f"{where}: unknown check option {option!r}")
    if not command:
        raise ValueError(f"{where}: a check needs a command")
    return Check(command, **kwargs)  # type: ignore[arg-type]


def visible(text: str) -> str:
    """The text with inline code, link targets and comments blanked."""
    text = re.sub(r"<!--.*?-->", " ", text, flags=re.S)
    text = re.sub(r"`[^`]*`", " ", text)
    return re.sub(r"\]\([^)]*\)", "]", text)


def is_measured(token: str) -> bool:
    """A decimal, an exponent, or an integer of 3+ digits that is not a year."""
    digits = token.lstrip("-−").replace(",", "")
    if "." in digits or "e" in digits.lower():
        return True
    return len(digits) >= 3 and not (len(digits) == 4 and 1950 <= int(digits) < 2050)


def measured_numbers(text: str) -> list[str]:
    """The measured number tokens of a block's visible text, in order."""
    return [
        m.group().lstrip("-−")
        for m in DOC_NUMBER.finditer(visible(text))
        if is_measured(m.group())
    ]


def tie(block: Block, markers: list[tuple[str, str, int]]) -> Block:
    """The block with its markers (kind, body, line) applied."""
    for kind, body, line in markers:
        where = f"{block.page}:{line}"
        if kind == "check":
            block.checks.append(parse_check(body, where))
            continue
        if kind == "test":
            if not body.startswith(":") or not body[1:].split():
                raise ValueError(f"{where}: write <!-- test: FILE::NAME ... -->")
            block.tests += body[1:].split()
            continue
        head, colon, reason = body.partition(":")
        if not colon or not reason.strip():
            raise ValueError(f"{where}: write <!-- given: REASON -->")
        if head.strip():
            block.given_numbers |= {n for n in re.split(r",\s+", head.strip()) if n}
        else:
            block.given = reason.strip()
    return block


def _paragraph_end(lines: list[str], start: int) -> int:
    """The index after the paragraph, list or table starting at ``start``."""
    i = start
    while i < len(lines) and lines[i].strip() and not FENCE.match(lines[i]):
        if lines[i].lstrip().startswith("<!--") and i > start:
            break
        i += 1
    return i


def blocks(page: str, text: str) -> list[Block]:
    """A page's blocks, each with the markers right before it."""
    lines = text.splitlines()
    out: list[Block] = []
    pending: list[tuple[str, str, int]] = []
    i = 0
    while i < len(lines):
        start = i
        if not lines[i].strip():
            i += 1
        elif lines[i].lstrip().startswith("<!--"):
            while "-->" not in lines[i]:
                i += 1
            comment = "\n".join(lines[start : i + 1])
            for kind, body in MARKER.findall(comment):
                pending.append((kind, " ".join(body.split()), start + 1))
            i += 1
        elif FENCE.match(lines[i]):
            read = lines[i].strip()[3:].strip() == "text" or bool(pending)
            i += 1
            while i < len(lines) and not FENCE.match(lines[i]):
                i += 1
            body = "\n".join(lines[start + 1 : i])
            numbers = measured_numbers(body.replace("`", " ")) if read else []
            out.append(tie(Block(page, start + 1, body, numbers=numbers), pending))
            pending = []
            i += 1
        else:
            i = _paragraph_end(lines, start)
            body = "\n".join(lines[start:i])
            block = Block(page, start + 1, body, numbers=measured_numbers(body))
            out.append(tie(block, pending))
            pending = []
    if pending:
        raise ValueError(f"{page}: a marker at the end of the page ties nothing")
    return out


def untied(block: Block) -> list[str]:
    """The block's measured numbers that no marker accounts for."""
    if block.given is not None or block.checks or block.tests:
        return []
    return [n for n in block.numbers if n not in block.given_numbers]


def to_float(token: str) -> float:
    """A page's or an output's token as a float."""
    return float(token.replace(",", "").replace("−", "-").lstrip("+-"))


def half_unit(token: str) -> float:
    """Half a unit of the token's last printed digit (its rounding)."""
    mantissa, _, exponent = token.replace(",", "").lower().partition("e")
    decimals = len(mantissa.partition(".")[2])
    power = int(exponent.replace("−", "-")) if exponent else 0
    return 0.5 * 10.0 ** (power - decimals)


def matches(token: str, value: float, within: float) -> bool:
    """Whether the page's token states ``value`` (its rounding, or ``within``)."""
    stated = to_float(token)
    slack = half_unit(token) * (1 + 1e-9) + within * abs(value)
    return abs(stated - abs(value)) <= slack


def output_numbers(text: str) -> list[float]:
    """Every number an output prints, in order, by magnitude."""
    values = []
    for m in OUTPUT_NUMBER.finditer(text):
        try:
            values.append(abs(float(m.group())))
        except ValueError:
            continue
    return values


def mismatches(block: Block, outputs: list[list[float]]) -> list[str]:
    """The block's numbers its commands' outputs do not give."""
    inputs = {
        n.lstrip("-") for c in block.checks for n in OUTPUT_NUMBER.findall(c.command)
    }
    within = max((c.within for c in block.checks), default=0.0)
    wanted = [
        n for n in block.numbers if n not in block.given_numbers and n not in inputs
    ]
    if any(c.ordered for c in block.checks):
        values = [v for out in outputs for v in out]
        k = 0
        for n, token in enumerate(wanted):
            while k < len(values) and not matches(token, values[k], within):
                k += 1
            if k == len(values):
                return wanted[n:]
            k += 1
        return []
    values = [v for out in outputs for v in out]
    return [t for t in wanted if not any(matches(t, v, within) for v in values)]


def pages() -> list[Path]:
    """The docs pages (the API pages hold no measured numbers)."""
    return sorted(DOCS.glob("*.md"))


def all_blocks() -> list[Block]:
    """Every block of every page."""
    return [b for p in pages() for b in blocks(p.name, p.read_text())]


def source_of_test(node_id: str) -> str:
    """The code of a test (``tests/f.py::name`` or ``::Class::name``), no docstring.

    Raises:
        LookupError: no such file or test.
    """
    path, *names = node_id.split("::")
    tree = ast.parse((ROOT / path).read_text())
    node: ast.AST = tree
    for name in names:
        found = [
            n
            for n in ast.iter_child_nodes(node)
            if isinstance(n, (ast.FunctionDef, ast.ClassDef)) and n.name == name
        ]
        if not found:
            raise LookupError(f"{node_id}: no {name} in {path}")
        node = found[0]
    body = list(getattr(node, "body", []))
    first = body[0] if body else None
    if isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant):
        body = body[1:]  # the docstring states, the code asserts
    return "\n".join(ast.unparse(statement) for statement in body)


def tied_blocks() -> list[Block]:
    """The blocks with at least one ``check:`` or ``test:``."""
    return [b for b in all_blocks() if b.checks or b.tests]


_RUNS: dict[str, tuple[int, str, float]] = {}

#: Whether this is a pytest-xdist worker: its neighbours load the machine, so
#: ``ratio`` checks (timing ratios) only run there, compared with ``-n 0``.
UNDER_XDIST = "PYTEST_XDIST_WORKER" in os.environ


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    """A folder that looks like the checkout, for the commands' relative paths."""
    folder = tmp_path_factory.mktemp("docs_numbers")
    for name in ("examples", "urdf", "benchmarks", "docs", "tests", "toolkit"):
        (folder / name).symlink_to(ROOT / name, target_is_directory=True)
    (folder / "pyproject.toml").symlink_to(ROOT / "pyproject.toml")
    (folder / "out").mkdir()
    return folder


def run(command: str, folder: Path) -> tuple[int, str, float]:
    """Exit status, output and wall time of ``command`` (once per session)."""
    if command not in _RUNS:
        env = dict(os.environ)
        env["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{env['PATH']}"
        env["MPLBACKEND"] = "Agg"
        start = time.perf_counter()
        proc = subprocess.run(
            ["bash", "-c", command],
            cwd=folder,
            capture_output=True,
            text=True,
            timeout=3600,  # compare_laws.py from scratch: about 25 min loaded
            stdin=subprocess.DEVNULL,
            env=env,
        )
        _RUNS[command] = (
            proc.returncode,
            proc.stdout + proc.stderr,
            time.perf_counter() - start,
        )
    return _RUNS[command]


def _tie_params():
    params = []
    for block in tied_blocks():
        marks = [pytest.mark.slow] if any(c.slow for c in block.checks) else []
        if marks:
            marks.append(pytest.mark.xdist_group("docs_slow"))
        params.append(pytest.param(block, marks=marks, id=f"{block.page}:{block.line}"))
    return params


def _page_params():
    params = []
    for page in pages():
        marks = []
        if page.name in PENDING:
            marks.append(
                pytest.mark.xfail(
                    strict=True,
                    reason=f"{PENDING[page.name]} numbers not tied yet",
                )
            )
        params.append(pytest.param(page.name, marks=marks, id=page.name))
    return params


@pytest.mark.parametrize("page", _page_params())
def test_every_measured_number_is_tied(page):
    """Each measured number of the page is tied to a command or marked as given."""
    found = [
        (b.line, n) for b in blocks(page, (DOCS / page).read_text()) for n in untied(b)
    ]
    assert not found, f"{len(found)} untied numbers in {page} (line, number): {found}"


def test_pending_counts_are_current():
    """The PENDING table states each pending page's count of untied numbers."""
    for page, count in PENDING.items():
        text = (DOCS / page).read_text()
        assert sum(len(untied(b)) for b in blocks(page, text)) == count, page


#: The slow ties (about 25 min in all: docs/testing.md) run only when asked,
#: outside the default ``pytest``: ``SMC_DOCS_SLOW=1 pytest -m slow
#: tests/docs/test_docs_numbers.py``, before a change that touches their numbers lands.
RUN_SLOW_TIES = os.environ.get("SMC_DOCS_SLOW") == "1"


@pytest.mark.parametrize("block", _tie_params())
def test_tied_numbers_reproduce(block, workdir):
    """The block's commands run, and every measured number it states is one
    they print or a literal of the tests it names."""
    if any(c.slow for c in block.checks) and not RUN_SLOW_TIES:
        pytest.skip("a slow docs tie: SMC_DOCS_SLOW=1 pytest -m slow runs it")
    outputs = []
    for check in block.checks:
        status, output, _ = run(check.command, workdir)
        assert status == 0, f"{check.command} exited {status}:\n{output[-3000:]}"
        if not check.timing and not (check.ratio and UNDER_XDIST):
            outputs.append(output_numbers(output))
    for node_id in block.tests:
        outputs.append(
            [abs(float(n)) for n in OUTPUT_NUMBER.findall(source_of_test(node_id))]
        )
    if not outputs:
        return
    missing = mismatches(block, outputs)
    assert not missing, (
        f"{block.page}:{block.line}: not in the output of "
        f"{[c.command for c in block.checks]} nor in {block.tests}: {missing}"
    )


class TestChecker:
    """The checker itself: it finds untied numbers and catches stale ones."""

    PAGE = (
        "Intro with no numbers, 2 arms.\n\n"
        "<!-- check: echo 'rmse 3.114e-03 and 0.2341' -->\n"
        "| a | b |\n|---|---|\n| 3.11e-3 | 0.234 |\n\n"
        "<!-- given: the paper's values -->\n"
        "The paper gives 12.5 and 0.75.\n\n"
        "<!-- given 0.3, 1,000: a constant of the code -->\n"
        "<!-- check: echo 1.70 -->\n"
        "It costs 1.7× (capped at 0.3).\n\n"
        "Untied: 1164 tests and 0.5 s, not `1.25` nor [x](a/1.5.md).\n"
    )

    def test_blocks_and_markers(self):
        """Markers tie the block right after them, and only it."""
        found = blocks("p.md", self.PAGE)
        assert [b.line for b in found] == [1, 4, 9, 13, 15]
        assert found[1].checks[0].command == "echo 'rmse 3.114e-03 and 0.2341'"
        assert found[2].given == "the paper's values"
        assert found[3].given_numbers == {"0.3", "1,000"} and found[3].given is None

    def test_untied_numbers_are_found(self):
        """A measured number with no marker is reported; code and links are not."""
        found = [n for b in blocks("p.md", self.PAGE) for n in untied(b)]
        assert found == ["1164", "0.5"]

    def test_a_stale_number_fails(self):
        """A number the output does not give, at the page's rounding, fails."""
        block = blocks("p.md", self.PAGE)[1]
        assert mismatches(block, [output_numbers("rmse 3.114e-03 and 0.2341")]) == []
        assert mismatches(block, [output_numbers("rmse 3.125e-03 and 0.2341")]) == [
            "3.11e-3"
        ]
        assert mismatches(block, [output_numbers("rmse 3.114e-03 and 0.2351")]) == [
            "0.234"
        ]

    def test_tolerance_and_order(self):
        """``within`` widens the match; ``in order`` needs the block's order."""
        block = Block("p", 1, "", [Check("x", within=0.01)], numbers=["1.70"])
        assert mismatches(block, [[1.71]]) == []
        assert mismatches(block, [[1.75]]) == ["1.70"]
        ordered = Block("p", 1, "", [Check("x", ordered=True)], numbers=["1.5", "2.5"])
        assert mismatches(ordered, [[1.5, 2.5]]) == []
        assert mismatches(ordered, [[2.5, 1.5]]) == ["2.5"]

    def test_test_markers(self):
        """A test: marker ties the block to the literals of the tests it names."""
        page = (
            "<!-- test: tests/docs/test_docs_numbers.py::TestChecker::test_rounding -->"
        )
        found = blocks("p.md", page + "\nIt is 0.2345 and 1,164 here.\n")[0]
        assert untied(found) == [] and found.tests
        source = source_of_test(found.tests[0])
        assert "0.2345" in source and "isnan" in source and "A number" not in source
        with pytest.raises(LookupError):
            source_of_test("tests/docs/test_docs_numbers.py::TestChecker::test_none")

    def test_options(self):
        """Each option of a check is read; the command keeps its own pipes."""
        check = parse_check(": a |b | slow | ratio | within 20%", "p.md:1")
        assert check == Check("a |b", within=0.2, slow=True, ratio=True)
        assert parse_check(": a | timing | in order", "p").timing

    def test_bad_markers_are_refused(self):
        """A check with an unknown option or no command, a bare given, fail."""
        for page in (
            "<!-- check: echo 1 | within one -->\nx 1.5\n",
            "<!-- check: -->\nx 1.5\n",
            "<!-- given -->\nx 1.5\n",
            "<!-- test: -->\nx 1.5\n",
            "x 1.5\n\n<!-- given: end -->\n",
        ):
            with pytest.raises(ValueError):
                blocks("p.md", page)

    def test_rounding(self):
        """A number matches the values that round to it, no others."""
        assert matches("0.234", 0.2345, 0.0) and not matches("0.234", 0.2346, 0.0)
        assert matches("1,164", 1164.0, 0.0) and not matches("1,164", 1165.0, 0.0)
        assert matches("3.11e-3", 0.003114, 0.0) and not matches("3.11e-3", 3.2e-3, 0)
        assert not math.isnan(half_unit("87.5"))


if __name__ == "__main__":  # python tests/docs/test_docs_numbers.py [PAGE...]: untied
    shown = sys.argv[1:]
    for page in pages():
        found = [
            (b.line, n) for b in blocks(page.name, page.read_text()) for n in untied(b)
        ]
        if found:
            print(f'    "{page.name}": {len(found)},')
        if page.name in shown:
            for line, number in found:
                print(f"  {page.name}:{line}: {number}")
