"""Other APIs onto the same simulation (Gymnasium)."""
