import numpy as np
import pytest

from roadevo.campaigns.multirun import Backend, PlannedRun, Progress, evolve_many, execute_run, local_layout
from roadevo.config import config_from_dict, config_to_dict, load_config
from roadevo.errors import RunDirError
from roadevo.evolution.run import evolve
from roadevo.evolution.rundir import read_generations

TINY = {
    "seed": 4,
    "generations": 2,
    "ga": {"population": 6, "elites": 1, "parents": 3},
    "environments": {"roads_per_generation": 1, "tiles": 8},
    "trial": {"max_steps": 30},
    "run": {"checkpoint_seconds": 0.0},
}


@pytest.mark.slow  # two spawned workers each load Numba and its cached kernels: 7 to 12 s
def test_two_runs_in_two_single_threaded_workers_match_runs_made_alone(tmp_path):
    cfg = config_from_dict(TINY)
    summaries = evolve_many(cfg, tmp_path / "many", 2, quiet=True, backend=Backend(workers=2, threads=1))
    assert [s.seed for s in summaries] == [4, 5]
    assert [s.threads for s in summaries] == [1, 1]  # NUMBA_NUM_THREADS=1 took effect in the workers
    for s in summaries:
        d = tmp_path / "many" / f"seed-{s.seed}"
        assert s.out == d and s.generations == 2
        assert load_config(d / "config.toml").seed == s.seed
        assert len(read_generations(d)) == 2
    alone = config_from_dict({**TINY, "seed": 5})
    evolve(alone, tmp_path / "alone")
    assert np.array_equal(np.load(tmp_path / "alone" / "best_genomes.npy"), np.load(tmp_path / "many" / "seed-5" / "best_genomes.npy"))
    assert summaries[1].best_fitness == max(r["best_fitness"] for r in read_generations(tmp_path / "alone"))
    # an existing set is not overwritten: refused before any worker starts
    with pytest.raises(RunDirError, match="seed-4: already holds a run; use --resume"):
        evolve_many(cfg, tmp_path / "many", 2, quiet=True)


def test_one_run_in_process_and_resume_continues_the_set(tmp_path, capsys):
    cfg = config_from_dict(TINY)
    with pytest.raises(RunDirError, match=r"no run of seeds 4\.\.5 to resume \(found: none\)"):
        evolve_many(cfg, tmp_path, 2, resume=True, quiet=True)
    [first] = evolve_many(cfg, tmp_path, 1)
    assert first.generations == 2 and (tmp_path / "seed-4" / "checkpoint.npz").exists()
    assert "seed-4: 2 generations" in capsys.readouterr().out
    # with resume the started run continues with its saved config (here extended), not the one
    # given, and the run never started starts from the one given
    other = {**TINY, "ga": {"population": 8, "elites": 1, "parents": 3}}
    again = evolve_many(config_from_dict(other), tmp_path, 2, resume=True, quiet=True, backend=Backend(workers=1), generations=3)
    assert [(s.seed, s.generations) for s in again] == [(4, 3), (5, 3)]
    assert len(read_generations(tmp_path / "seed-4")) == 3
    assert load_config(tmp_path / "seed-4" / "config.toml") == config_from_dict({**TINY, "generations": 3})
    assert load_config(tmp_path / "seed-5" / "config.toml") == config_from_dict({**other, "seed": 5, "generations": 3})


def test_local_layout_uses_the_machine():
    assert local_layout(Backend(), n_runs=10, cpus=2) == (2, 1)
    assert local_layout(Backend(), n_runs=10, cpus=64) == (10, 6)
    assert local_layout(Backend(), n_runs=1, cpus=16) == (1, 16)
    assert local_layout(Backend(workers=3, threads=2), n_runs=2, cpus=2) == (2, 2)


def test_multirun_imports_nothing_that_loads_numba():
    """A local worker unpickles its initializer from this module before that sets NUMBA_NUM_THREADS."""
    import subprocess
    import sys

    code = "import sys, roadevo.campaigns.multirun; print('numba' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.split() == ["False"]


def test_a_run_in_its_post_steps_is_shown_as_such(tmp_path):
    """The bar tells a finished evolution still in its post-steps from one still evolving."""
    events = []
    run = PlannedRun(0, "seed-4", 4, tmp_path / "seed-4", config_to_dict(config_from_dict(TINY)), post={"test1_top": 1})
    execute_run(run, None, lambda *event: events.append(event))
    kinds = [e[0] for e in events]
    assert kinds == ["start", "gen", "gen", "post", "done"]
    assert (tmp_path / "seed-4" / "test1" / "table2.md").exists()

    progress = Progress([run, run], totals=[2, 2], done=[0, 0], quiet=False, desc="runs")
    shown = []
    for event in events:
        progress.event(*event)
        shown.append(progress.bar.postfix)
    progress.close()
    assert "0 done, 1 running, 1 left" in shown[kinds.index("gen")]
    assert "0 done, 0 running, 1 left, 1 in post-steps" in shown[kinds.index("post")]
    assert "1 done, 0 running, 1 left" in shown[-1] and "post-steps" not in shown[-1]
