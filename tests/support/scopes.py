"""Fixture scopes that turn per test while mutmut maps tests to code."""

import os


def _mapping_tests_to_code() -> bool:
    """True while mutmut records which code each test runs (its "stats" run)."""
    return os.environ.get("MUTANT_UNDER_TEST") == "stats"


def per_session(fixture_name, config):
    """Session scope, but per test while mutmut maps tests to code.

    mutmut credits a test with the functions run during it; a shared fixture
    runs inside the first test that asks for it only, so the tests that reuse
    it would never be run against a mutant of, say, the IK. Per-test fixtures
    during that one run fix the map; every other run keeps the shared ones.
    """
    return "function" if _mapping_tests_to_code() else "session"


def per_module(fixture_name, config):
    """Module scope, but per test while mutmut maps tests to code."""
    return "function" if _mapping_tests_to_code() else "module"
