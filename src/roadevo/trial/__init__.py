"""One batched trial, pure simulation: the fitness function (equations 4-6) and the trial engine
that runs every (genome, environment) pair of a call in one parallel Numba kernel."""
