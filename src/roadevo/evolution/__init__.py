"""Evolution: the generation loop, its records and checkpoints."""
