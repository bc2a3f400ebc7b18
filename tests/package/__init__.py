"""The package as a whole: its public names and its import layers."""
