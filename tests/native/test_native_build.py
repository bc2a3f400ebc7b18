"""The build (scikit-build-core): metadata from the package, the checkout imported."""

from __future__ import annotations

import importlib.metadata
import pathlib

import pytest

import toolkit

ROOT = pathlib.Path(__file__).resolve().parents[2]


def test_description_is_the_package_docstring():
    """pyproject's static description is toolkit's one-line docstring."""
    tomllib = pytest.importorskip("tomllib")  # Python >= 3.11
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert project["description"] == toolkit.__doc__.strip()
    assert "version" in project["dynamic"]


def test_installed_version_is_the_package_version():
    """The version the build read (regex on toolkit/__init__.py) is __version__."""
    assert importlib.metadata.version("smc-toolkit") == toolkit.__version__


def test_an_editable_install_imports_the_checkout():
    """Run from the checkout, toolkit's Python files are the checkout's."""
    location = pathlib.Path(toolkit.__file__).resolve()
    installed = "site-packages" in str(location)
    assert installed or location.parent == ROOT / "toolkit"
