"""toolkit.study: scenarios, the experiment engine, metrics and figures."""
