"""The test suite, by subject: one folder per toolkit subpackage, plus programs/,
properties/, docs/ and package/ (docs/testing.md, "The suite")."""
