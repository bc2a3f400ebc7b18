"""The package's import graph: the layer order of pyproject.toml, no cycles."""

from __future__ import annotations

import re
from pathlib import Path

import grimp
import pytest

tomllib = pytest.importorskip("tomllib")

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def graph() -> grimp.ImportGraph:
    return grimp.build_graph("toolkit")


def contract_layers() -> list[list[str]]:
    """The layers of the import-linter contract, top first, as module lists."""
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())
    (contract,) = [
        c for c in config["tool"]["importlinter"]["contracts"] if c["type"] == "layers"
    ]
    return [[m.strip() for m in layer.split("|")] for layer in contract["layers"]]


def test_no_import_cycle(graph):
    """No module of toolkit reaches itself through its imports."""
    cycles = []
    for module in sorted(graph.modules):
        for imported in graph.find_modules_directly_imported_by(module):
            if imported != module and graph.chain_exists(imported, module):
                chain = graph.find_shortest_chain(imported, module)
                cycles.append(" -> ".join((module, *chain)))
    assert cycles == []


def test_layers_are_kept(graph):
    """No module imports a module of a higher layer (the contract, via grimp)."""
    layers = contract_layers()
    illegal = []
    for i, upper in enumerate(layers):
        for lower in layers[i + 1 :]:
            for low in lower:
                for up in upper:
                    if graph.chain_exists(low, up, as_packages=True):
                        illegal.append(f"{low} -> {up}")
    assert illegal == []


def test_every_subpackage_is_in_a_layer(graph):
    """Each subpackage and top-level module of toolkit has its place in the order."""
    placed = {m for layer in contract_layers() for m in layer}
    children = {m for m in graph.find_children("toolkit")} - {"toolkit.__main__"}
    assert children <= placed, sorted(children - placed)


def test_library_never_imports_the_cli(graph):
    """Text grammars stay in toolkit.cli: no other subpackage imports it."""
    importers = {
        m.split(".")[1]
        for m in graph.find_modules_that_directly_import("toolkit.cli")
        | {
            m
            for c in graph.find_descendants("toolkit.cli")
            for m in graph.find_modules_that_directly_import(c)
        }
        if not m.startswith("toolkit.cli")
    }
    assert importers == set()


def test_architecture_page_follows_the_layers():
    """docs/architecture.md lists the package's layers bottom first, in the
    contract's order, and every layer of the contract is on it."""
    page = (ROOT / "docs" / "architecture.md").read_text()
    table = page.split("## The layers, bottom up", 1)[1].split("\n## ", 1)[0]
    rows = re.findall(r"^\| `toolkit/(\w+)[/.`]", table, flags=re.M)
    named = [
        re.findall(r"`toolkit/(\w+)[/.`]", line)
        for line in table.splitlines()
        if line.startswith("| `toolkit/")
    ]
    level = {
        m.split(".")[1]: i
        for i, layer in enumerate(reversed(contract_layers()))
        for m in layer
    }
    levels = [level[r] for r in rows if r in level]
    assert levels == sorted(levels), rows
    assert {m for row in named for m in row} >= set(level)


def test_readme_layout_links_the_architecture():
    """The README's layout names every subpackage and links the architecture page."""
    readme = (ROOT / "README.md").read_text()
    table = readme.split("## Layout", 1)[1].split("\n## ", 1)[0]
    assert "docs/architecture.md" in table
    subpackages = {
        m.split(".")[1]
        for layer in contract_layers()
        for m in layer
        if (ROOT / "toolkit" / m.split(".")[1]).is_dir()
    }
    named = set(re.findall(r"`(\w+)/`", table))
    assert subpackages <= named, sorted(subpackages - named)
