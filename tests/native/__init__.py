"""toolkit.native: the compiled loop and its build."""
