"""Orchestration: many evolutionary runs on local workers or Ray (``multirun.py``), the
post-steps of a run (``post_steps.py``) and campaigns of config variants × seeds with their
aggregate (``campaign.py``). Nothing here is imported at package import: a worker process
must set ``NUMBA_NUM_THREADS`` before anything loads Numba."""
