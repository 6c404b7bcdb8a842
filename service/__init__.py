"""The Rotation Service: a FastAPI app over the pure numpy core in ``core``."""
