"""toolkit.realtime: the real-time runner and its faults."""
