"""Evolution: the generation loop (``run.py``) and the run-directory format it writes (``rundir.py``)."""
