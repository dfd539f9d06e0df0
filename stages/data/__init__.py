"""Data: collection in the simulator, datasets read at the networks' size, memory windows, tasks, images."""
