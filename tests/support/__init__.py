"""Helpers shared by the tests: closed forms, test doubles, program runners."""
