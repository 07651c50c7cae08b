"""Evaluation: agents, single trials (replay), the post-evaluation tests, the NumPy oracle."""
