"""A run kept small for the repository: best_genomes.kept.npz in place of best_genomes.npy."""

import json
import shutil

import numpy as np
import pytest

from helpers import SMALL_RUN as SMALL
from helpers import assert_same_run, load_experiment
from roadevo.config import config_from_dict
from roadevo.errors import RunDirError
from roadevo.evaluation.agents import load_agent
from roadevo.evaluation.postevaluation import generations_for_test1, select_test1_agents
from roadevo.evolution.rundir import (KEPT_BEST_GENOMES_FILE, best_genome_of, keep_best_genomes, load_best_genomes,
                                      read_generations)
from roadevo.evolution.run import evolve


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    run = tmp_path_factory.mktemp("kept") / "seed-4"
    evolve(config_from_dict(SMALL), run)
    return run


def _archived_copy(finished, tmp_path, keep):
    """A copy of the finished run as a clone of the repository has it: no checkpoints, and only
    the kept best genomes."""
    run = tmp_path / "seed-4"
    shutil.copytree(finished, run)
    keep_best_genomes(run, keep)
    for name in ("best_genomes.npy", "checkpoint.npz", "checkpoint.prev.npz"):
        (run / name).unlink()
    return run


def test_only_the_kept_generations_come_back_and_the_others_are_named(finished, tmp_path):
    full = load_best_genomes(finished)
    run = _archived_copy(finished, tmp_path, keep=[4, 1, 4])
    kept = load_best_genomes(run)
    assert kept.shape == full.shape
    assert np.array_equal(kept[[1, 4]], full[[1, 4]])
    assert np.isnan(kept[[0, 2, 3, 5]]).all()
    assert np.array_equal(best_genome_of(kept, 4, run), full[4])
    with pytest.raises(RunDirError, match=r"best_genomes.kept.npz: generation 2's best genome was not kept.*config.toml"):
        best_genome_of(kept, 2, run)
    with pytest.raises(RunDirError, match="generation 2's best genome was not kept"):
        load_agent(run, generation=2)
    assert np.array_equal(load_agent(run, generation=1).genome, full[1])


def test_test1_agents_of_a_kept_run_are_the_full_runs(finished, tmp_path):
    top = 3
    run = _archived_copy(finished, tmp_path, keep=generations_for_test1(read_generations(finished), top))
    ours, theirs = select_test1_agents(run, top=top), select_test1_agents(finished, top=top)
    assert [a.label for a in ours] == [a.label for a in theirs]
    assert all(np.array_equal(a.genome, b.genome) for a, b in zip(ours, theirs))
    with pytest.raises(RunDirError, match="was not kept"):
        select_test1_agents(run, top=top + 1)


def test_a_kept_run_is_extended_by_re_evolving_it_and_its_kept_genomes_are_checked(finished, tmp_path):
    run = _archived_copy(finished, tmp_path / "a", keep=[0, 3])
    evolve(None, run, resume=True, generations=8)
    evolve(config_from_dict({**SMALL, "generations": 8}), tmp_path / "straight")
    (run / KEPT_BEST_GENOMES_FILE).unlink()  # left as it was; best_genomes.npy, written again in full, now rules
    assert_same_run(run, tmp_path / "straight")

    tampered = _archived_copy(finished, tmp_path / "b", keep=[0, 3])
    with np.load(tampered / KEPT_BEST_GENOMES_FILE) as z:
        arrays = {k: z[k].copy() for k in z.files}
    arrays["genomes"][1, 7] = 0.5 if arrays["genomes"][1, 7] != 0.5 else 0.25
    np.savez_compressed(tampered / KEPT_BEST_GENOMES_FILE, **arrays)
    with pytest.raises(RunDirError, match="generation 3's best genome differs from the recorded one"):
        evolve(None, tampered, resume=True, generations=8)


def test_a_damaged_or_inconsistent_kept_file_is_named(finished, tmp_path):
    run = _archived_copy(finished, tmp_path, keep=[1])
    path = run / KEPT_BEST_GENOMES_FILE
    np.savez_compressed(path, generations=np.array([3, 1]), genomes=np.zeros((2, 243)), n_generations=np.array(6))
    with pytest.raises(RunDirError, match="'generations' must rise strictly"):
        load_best_genomes(run)
    np.savez_compressed(path, generations=np.array([1]), genomes=np.zeros((1, 243)))
    with pytest.raises(RunDirError, match="no array 'n_generations'"):
        load_best_genomes(run)
    path.write_bytes(b"not a zip")
    with pytest.raises(RunDirError, match="best_genomes.kept.npz: damaged"):
        load_best_genomes(run)
    with pytest.raises(RunDirError, match="cannot keep generations 2..9"):
        keep_best_genomes(finished, [2, 9])


def test_the_script_keeps_test1s_generations_and_the_named_agents(finished, tmp_path):
    script = load_experiment("keep_test1_genomes")
    run = tmp_path / "seed-4"
    shutil.copytree(finished, run)
    (run / "test2").mkdir()
    (run / "test2" / "postevaluation.json").write_text(json.dumps({"agents": [{"label": "4-5", "generation": 5}]}))
    (run / "test1").mkdir()
    (run / "test1" / "postevaluation.json").write_text(json.dumps({"top": 2, "agents": []}))
    expected = sorted(set(generations_for_test1(read_generations(run), 2)) | {5})
    assert script.kept_generations(run) == expected
    assert script.main([str(run)]) == 0
    with np.load(run / KEPT_BEST_GENOMES_FILE) as z:
        assert z["generations"].tolist() == expected and int(z["n_generations"]) == 6
