"""Evolution: fitness, the genetic algorithm, the batched trial engine and the run loop."""
