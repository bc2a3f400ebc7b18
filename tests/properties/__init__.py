"""Properties stated once across layers, and hypothesis property tests."""
