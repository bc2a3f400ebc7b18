"""The docs' numbers and statements, measured (docs/testing.md)."""
