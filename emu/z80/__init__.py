"""The CPU core: a Z-80 that knows nothing of the machine around it."""
