"""Pictures and numbers made from worlds, runs and evaluations."""
