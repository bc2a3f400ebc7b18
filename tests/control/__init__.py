"""toolkit.control: the laws, their gains, surfaces and registry."""
