"""toolkit.sweep: sweeps, tuning, their faults and figures."""
