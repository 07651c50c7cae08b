"""Evaluation: computing on agents without writing files: agents, single trials (replay), traced
trials for the figures, the post-evaluation tests, the table of runs, the NumPy oracle."""
