"""toolkit.sim: the loop, plants, batches, saturation and sensing."""
