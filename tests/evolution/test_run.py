import csv
import math
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from helpers import SMALL_RUN as SMALL
from helpers import assert_same_records, assert_same_run, deterministic_columns, kill_9_mid_run, reproduces, roadevo_command
from roadevo.config import ExperimentConfig, config_from_dict, config_to_dict, load_config, replace
from roadevo.evolution.run import draw_environments, evolve
from roadevo.scene.scenes import colour_scene


def test_same_seed_same_files(tmp_path):
    cfg = config_from_dict(SMALL)
    evolve(cfg, tmp_path / "a")
    evolve(cfg, tmp_path / "b")
    assert deterministic_columns(tmp_path / "a") == deterministic_columns(tmp_path / "b")
    a, b = np.load(tmp_path / "a" / "best_genomes.npy"), np.load(tmp_path / "b" / "best_genomes.npy")
    assert a.shape == (6, 243) and np.array_equal(a, b)
    assert (tmp_path / "a" / "config.toml").read_text() == (tmp_path / "b" / "config.toml").read_text()
    assert load_config(tmp_path / "a" / "config.toml") == cfg
    other = config_from_dict({**SMALL, "seed": 5})
    evolve(other, tmp_path / "c")
    assert not np.array_equal(a, np.load(tmp_path / "c" / "best_genomes.npy"))


def test_worst_scene_weight_ranks_by_the_blend_of_the_mean_and_the_worst_scene(tmp_path):
    w = 0.5
    cfg = config_from_dict({**SMALL, "fitness": {"worst_scene_weight": w}})
    records = evolve(cfg, tmp_path / "blend").records
    for rec in records:
        scenes = [rec["best_scene1_fitness"], rec["best_scene2_fitness"]]  # one trial each
        assert rec["best_fitness"] == pytest.approx((1 - w) * np.mean(scenes) + w * min(scenes), rel=1e-12)
    # a blend that differs from the mean somewhere changes what is selected, so the run differs
    plain = evolve(config_from_dict(SMALL), tmp_path / "plain").records
    assert [r["best_fitness"] for r in records] != [r["best_fitness"] for r in plain]
    assert load_config(tmp_path / "blend" / "config.toml").fitness.worst_scene_weight == w

    # from generation 3 on: the first three generations are the plain run's, bit for bit
    late = evolve(config_from_dict({**SMALL, "fitness": {"worst_scene_weight": w, "worst_scene_from_generation": 3}}),
                  tmp_path / "late").records
    without_seconds = lambda rs: [{k: v for k, v in r.items() if k != "seconds"} for r in rs]  # noqa: E731
    assert without_seconds(late[:3]) == without_seconds(plain[:3])
    for rec in late[3:]:
        scenes = [rec["best_scene1_fitness"], rec["best_scene2_fitness"]]
        assert rec["best_fitness"] == pytest.approx((1 - w) * np.mean(scenes) + w * min(scenes), rel=1e-12)


def test_a_blend_started_by_the_escape_is_the_blend_from_that_generation(tmp_path, monkeypatch):
    """fitness.worst_scene_after_escape, with the escape rule shrunk to SMALL's six generations
    (a 2-generation window, the ceiling just below the first window mean that beats all before
    it): the run is bit for bit the one blended from the generation after that window, and
    Test I takes its generations from there."""
    from roadevo.evaluation.postevaluation import test1_generations
    from roadevo.trial import fitness

    plain = [r["best_fitness"] for r in evolve(config_from_dict(SMALL), tmp_path / "plain").records]
    window = 2
    means = [(plain[i] + plain[i + 1]) / 2 for i in range(len(plain) - 1)]
    first = next(i for i in range(1, len(means)) if means[i] > max(means[:i]))  # the window that escapes
    monkeypatch.setattr(fitness, "ESCAPE_WINDOW", window)
    monkeypatch.setattr(fitness, "BLIND_DRIVER_CEILING", max(means[:first]))
    start = first + window
    blend = {"worst_scene_weight": 0.5}
    escaped = evolve(config_from_dict({**SMALL, "fitness": {**blend, "worst_scene_after_escape": True}}), tmp_path / "escape")
    fixed = evolve(config_from_dict({**SMALL, "fitness": {**blend, "worst_scene_from_generation": start}}), tmp_path / "fixed")
    assert 2 <= start < SMALL["generations"]
    assert deterministic_columns(tmp_path / "escape") == deterministic_columns(tmp_path / "fixed")
    assert [r["best_fitness"] for r in escaped.records] == [r["best_fitness"] for r in fixed.records]
    assert [r["best_fitness"] for r in escaped.records[:start]] == plain[:start]
    chosen = test1_generations(tmp_path / "escape", top=10)
    assert sorted(chosen) == list(range(start, SMALL["generations"])) == sorted(test1_generations(tmp_path / "fixed", top=10))
    monkeypatch.setattr(fitness, "BLIND_DRIVER_CEILING", math.inf)  # a run that never escapes: never blended
    evolve(config_from_dict({**SMALL, "fitness": {**blend, "worst_scene_after_escape": True}}), tmp_path / "never")
    assert deterministic_columns(tmp_path / "never") == deterministic_columns(tmp_path / "plain")


def test_environments_are_new_each_generation_and_shared_within(tmp_path):
    cfg = config_from_dict(SMALL)
    e0, e1 = draw_environments(cfg, 0), draw_environments(cfg, 1)
    assert len(e0) == 2 and e0[0].road is e0[1].road  # one road in both scenes
    assert not np.allclose(e0[0].road.centres, e1[0].road.centres)
    assert e0[0].noise_seed != e0[1].noise_seed
    again = draw_environments(cfg, 0)
    assert np.array_equal(again[0].road.centres, e0[0].road.centres) and again[1].noise_seed == e0[1].noise_seed


def test_evolution_draws_its_roads_by_the_configs_tile_angle_reading():
    cumulative = config_from_dict(SMALL)
    absolute = config_from_dict({**SMALL, "environments": {**SMALL.get("environments", {}), "tile_angles": "absolute"}})
    for generation in (0, 7):
        c, a = draw_environments(cumulative, generation), draw_environments(absolute, generation)
        assert [e.noise_seed for e in c] == [e.noise_seed for e in a] and [e.start_heading for e in c] == [e.start_heading for e in a]
        np.testing.assert_allclose(np.diff(c[0].road.headings), a[0].road.headings[1:], atol=1e-14)


def test_evolution_shows_its_roads_in_the_configs_scene_contrast():
    high = config_from_dict({**SMALL, "environments": {**SMALL.get("environments", {}), "scene_contrast": 0.6}})
    default, contrasted = draw_environments(config_from_dict(SMALL), 3), draw_environments(high, 3)
    assert [e.noise_seed for e in default] == [e.noise_seed for e in contrasted]
    for d, c in zip(default, contrasted):
        number = int(d.scene.name.removeprefix("scene"))
        assert d.scene is colour_scene(number) and c.scene is colour_scene(number, 0, 0.6)


def test_refuses_to_overwrite_and_resume_needs_a_run(tmp_path):
    from roadevo.errors import RunDirError

    cfg = config_from_dict({**SMALL, "generations": 1})
    evolve(cfg, tmp_path / "r")
    with pytest.raises(RunDirError, match="--resume"):
        evolve(cfg, tmp_path / "r")
    with pytest.raises(RunDirError, match="nothing: no such run directory"):
        evolve(None, tmp_path / "nothing", resume=True)
    (tmp_path / "empty").mkdir()
    with pytest.raises(RunDirError, match=r"empty: no config\.toml \(not a run directory\)"):
        evolve(None, tmp_path / "empty", resume=True)
    with pytest.raises(RunDirError, match="another config"):
        evolve(config_from_dict({**SMALL, "seed": 99}), tmp_path / "r", resume=True)


def test_resume_extends_a_finished_run_like_a_longer_one(tmp_path):
    evolve(config_from_dict({**SMALL, "generations": 3}), tmp_path / "short")
    evolve(None, tmp_path / "short", resume=True, generations=6)
    evolve(config_from_dict(SMALL), tmp_path / "long")
    assert deterministic_columns(tmp_path / "short") == deterministic_columns(tmp_path / "long")


@pytest.mark.slow
def test_resume_after_kill_9_matches_uninterrupted_run(tmp_path):
    import tomli_w

    cfg_data = {**SMALL, "generations": 40}
    cfg_file = tmp_path / "small.toml"
    cfg_file.write_text(tomli_w.dumps(cfg_data))
    evolve(config_from_dict(cfg_data), tmp_path / "straight")
    killed = tmp_path / "killed"
    kill_9_mid_run(roadevo_command("evolve", "--config", str(cfg_file), "--out", str(killed), "--quiet"), killed, 40, after=5)
    subprocess.run(roadevo_command("evolve", "--out", str(killed), "--resume", "--quiet"), check=True, timeout=600)
    assert_same_run(killed, tmp_path / "straight")
    assert not list(killed.glob("*.tmp"))


RECORDED_RUN = Path(__file__).resolve().parents[2] / "docs" / "results" / "runs" / "seed-6"


@pytest.mark.parametrize("generation", [0, 1072, 1999])
def test_recorded_replication_run_is_reproduced_to_the_bit(generation):
    # docs/results was made by an earlier version of the engine: the current code must give the
    # recorded best fitness of a generation exactly, or those results no longer reproduce.
    from roadevo.evolution.run import trial_settings
    from roadevo.trial.engine import TrialEngine

    cfg = load_config(RECORDED_RUN / "config.toml")
    with open(RECORDED_RUN / "generations.csv", newline="") as f:
        row = list(csv.DictReader(f))[generation]
    genome = np.load(RECORDED_RUN / "best_genomes.npy")[generation]
    engine = TrialEngine(draw_environments(cfg, generation), trial_settings(cfg), cfg.camera)
    fitness = engine.run(genome[None]).individual_fitness()[0]
    assert reproduces(fitness, float(row["best_fitness"])), (fitness, row["best_fitness"])  # helpers.RECORDS_CPU_VENDOR


RECORDED_LAB_RUN = Path(__file__).resolve().parents[2] / "docs" / "results" / "screen" / "runs" / "lab" / "seed-101"
READINGS = Path(__file__).resolve().parents[2] / "experiments" / "readings"


def test_recorded_lab_reading_run_is_reproduced_from_scratch(tmp_path):
    """The lab reading (per-layer ranges, proportional-above-baseline selection) end to end: a fresh
    evolution with the recorded run's config gives its first generations' records and best
    genomes to the bit — initial population, environments, evaluation and breeding."""
    cfg = load_config(RECORDED_LAB_RUN / "config.toml")
    assert cfg.ga.selection == "proportional-above-baseline" and cfg.genes.weight_hidden == (-10.0, 10.0)
    # the lab reading is the default at the lab's scene contrast: `roadevo evolve --config
    # experiments/readings/lab.toml --seed 101` makes this run
    lab_contrast = {**config_to_dict(ExperimentConfig())["environments"], "scene_contrast": 0.2}
    assert cfg == replace(ExperimentConfig(), seed=101, generations=cfg.generations, environments=lab_contrast)
    assert cfg == replace(load_config(READINGS / "lab.toml"), seed=101)
    out = tmp_path / "lab"
    evolve(replace(cfg, generations=3), out)
    assert_same_records(deterministic_columns(out), deterministic_columns(RECORDED_LAB_RUN)[:3])
    assert reproduces(np.load(out / "best_genomes.npy"), np.load(RECORDED_LAB_RUN / "best_genomes.npy")[:3])


RECORDED_DEFAULT_RUN = RECORDED_LAB_RUN.parents[3] / "high-contrast-2000" / "high-contrast" / "seed-201"


def test_recorded_default_run_is_reproduced_from_scratch(tmp_path):
    """The default (the lab reading at the scene contrast 0.6) end to end: a fresh
    `roadevo evolve --seed 201` gives the recorded run's first generations to the bit. Its full
    best genomes are not committed (kept ones only, all late), so the check is on the records:
    best, mean, spread, median, worst and per-scene fitness and the best index of each
    generation, which a different population, environment or breeding step would change."""
    cfg = load_config(RECORDED_DEFAULT_RUN / "config.toml")
    assert cfg == replace(ExperimentConfig(), seed=201, generations=cfg.generations)
    assert cfg.environments.scene_contrast == 0.6
    out = tmp_path / "default"
    evolve(replace(cfg, generations=3), out)
    recorded = deterministic_columns(RECORDED_DEFAULT_RUN)[:3]
    assert_same_records(deterministic_columns(out), recorded)
    assert len({r["best_fitness"] for r in recorded}) == 3  # three distinct generations, not a constant

# --- run directories that defend themselves ----------------------------------------------------

DAMAGE_CFG = {**SMALL, "generations": 4}


@pytest.fixture
def two_saves(tmp_path):
    """A run stopped after generation 3 of 4, saved at every generation (so a previous
    checkpoint exists), and the same run finished without interruption, to compare with."""
    evolve(config_from_dict({**DAMAGE_CFG, "generations": 3}), tmp_path / "r")
    (tmp_path / "r" / "config.toml").write_text((tmp_path / "r" / "config.toml").read_text().replace("generations = 3", "generations = 4"))
    evolve(config_from_dict(DAMAGE_CFG), tmp_path / "straight")
    return tmp_path / "r", tmp_path / "straight"


def _same_run(a: Path, b: Path):
    assert deterministic_columns(a) == deterministic_columns(b)
    assert np.array_equal(np.load(a / "best_genomes.npy"), np.load(b / "best_genomes.npy"))
    with np.load(a / "checkpoint.npz") as x, np.load(b / "checkpoint.npz") as y:
        assert np.array_equal(x["population"], y["population"])


def test_checkpoint_keeps_the_previous_one_with_a_checksum(two_saves):
    run, _ = two_saves
    with np.load(run / "checkpoint.npz") as z, np.load(run / "checkpoint.prev.npz") as p:
        assert int(z["next_generation"]) == 3 and int(p["next_generation"]) == 2
        assert len(str(z["checksum"])) == 64


def test_truncated_checkpoint_falls_back_to_the_previous_one(two_saves, capsys):
    run, straight = two_saves
    data = (run / "checkpoint.npz").read_bytes()
    (run / "checkpoint.npz").write_bytes(data[: len(data) // 2])
    evolve(None, run, resume=True)
    err = capsys.readouterr().err
    assert "checkpoint.npz: damaged checkpoint" in err and "resuming from" in err and "generation 2" in err
    assert (run / "checkpoint.damaged.npz").read_bytes() == data[: len(data) // 2]
    _same_run(run, straight)


def _rewrite(path: Path, **changes):
    with np.load(path) as z:
        arrays = {k: z[k] for k in z.files}
    arrays.update(changes)
    with open(path, "wb") as f:
        np.savez(f, **arrays)


def test_nan_population_is_refused_or_replaced(two_saves, capsys):
    from roadevo.errors import RunDirError

    run, straight = two_saves
    with np.load(run / "checkpoint.npz") as z:
        pop = z["population"].copy()
    pop[:] = np.nan
    _rewrite(run / "checkpoint.npz", population=pop)  # with its old checksum: caught either way
    evolve(None, run, resume=True)
    assert "checksum mismatch" in capsys.readouterr().err
    _same_run(run, straight)
    # the same damage without a checksum, and no previous checkpoint: a named refusal
    (run / "checkpoint.prev.npz").unlink()
    with np.load(run / "checkpoint.npz") as z:
        arrays = {k: z[k] for k in z.files if k != "checksum"}
    arrays["population"][0, 7] = np.nan
    with open(run / "checkpoint.npz", "wb") as f:
        np.savez(f, **arrays)
    with pytest.raises(RunDirError, match=r"checkpoint.npz: checkpoint 'population' row 0 gene 7 = nan: genes must be finite"):
        evolve(None, run, resume=True, generations=5)


def test_checkpoint_from_another_config_or_out_of_step_with_generations_csv(two_saves):
    from roadevo.errors import RunDirError

    run, _ = two_saves
    (run / "checkpoint.prev.npz").unlink()
    cfg_text = (run / "config.toml").read_text()
    (run / "config.toml").write_text(cfg_text.replace("population = 8", "population = 10"))
    with pytest.raises(RunDirError, match=r"'population' has shape \(8, 243\), expected \(10, 243\)"):
        evolve(None, run, resume=True)
    (run / "config.toml").write_text(cfg_text)
    lines = (run / "generations.csv").read_text().splitlines()
    (run / "generations.csv").write_text("\n".join(lines[:2]) + "\n")
    with pytest.raises(RunDirError, match="records 3 generations but generations.csv has only 1 rows"):
        evolve(None, run, resume=True)


def test_resume_without_checkpoint_refuses_when_work_was_recorded(two_saves, tmp_path):
    from roadevo.errors import RunDirError

    run, _ = two_saves
    (run / "checkpoint.npz").unlink()
    (run / "checkpoint.prev.npz").unlink()
    with pytest.raises(RunDirError, match="checkpoint.npz: missing, but generations.csv records 3 generations"):
        evolve(None, run, resume=True)
    # killed before its first save: nothing was done, so it starts from 0
    fresh = tmp_path / "fresh"
    fresh.mkdir()
    (fresh / "config.toml").write_text((run / "config.toml").read_text())
    evolve(None, fresh, resume=True)
    _same_run(fresh, tmp_path / "straight")


def test_finished_run_without_its_checkpoints_is_archived_and_extended_by_re_evolving_it(tmp_path):
    from roadevo.errors import RunDirError

    run = tmp_path / "r"
    evolve(config_from_dict({**SMALL, "generations": 3}), run)
    columns, best = deterministic_columns(run), np.load(run / "best_genomes.npy")
    files = {name: (run / name).read_bytes() for name in ("config.toml", "generations.csv", "best_genomes.npy")}
    for name in ("checkpoint.npz", "checkpoint.prev.npz"):
        (run / name).unlink()
    state = evolve(None, run, resume=True)  # finished: nothing to do, the records come back
    assert state.next_generation == 3 and [r["generation"] for r in state.records] == [0, 1, 2]
    assert np.array_equal(np.array(state.best_genomes), best) and deterministic_columns(run) == columns
    assert not (run / "checkpoint.npz").exists()

    # a record the code does not reproduce: refused, naming the generation and the column; nothing changes
    tampered = tmp_path / "tampered"
    shutil.copytree(run, tampered)
    lines = (tampered / "generations.csv").read_text().splitlines(keepends=True)
    header, row = lines[0].split(","), lines[2].split(",")
    row[header.index("mean_fitness")] = repr(float(row[header.index("mean_fitness")]) + 1e-9)
    lines[2] = ",".join(row)
    (tampered / "generations.csv").write_text("".join(lines))
    before = {name: (tampered / name).read_bytes() for name in ("config.toml", "generations.csv", "best_genomes.npy")}
    with pytest.raises(RunDirError, match="generation 1 gave mean_fitness = .* but the record says"):
        evolve(None, tampered, resume=True, generations=6)
    assert {name: (tampered / name).read_bytes() for name in before} == before
    assert not (tampered / "checkpoint.npz").exists()

    # extended: evolved again from generation 0, checked against the records, then continued
    told = []
    state = evolve(None, run, resume=True, generations=6, on_re_evolve=told.append)
    assert state.next_generation == 6 and told == [3]
    evolve(config_from_dict({**SMALL, "generations": 6}), tmp_path / "straight")
    assert_same_run(run, tmp_path / "straight")
    assert (run / "generations.csv").read_bytes().startswith(files["generations.csv"])  # the records' own seconds kept

    np.save(run / "best_genomes.npy", best[:2])  # best genomes short of the records: not a finished run
    for name in ("checkpoint.npz", "checkpoint.prev.npz"):
        (run / name).unlink()
    with pytest.raises(RunDirError, match="missing, but generations.csv records 6 generations"):
        evolve(None, run, resume=True)
    with pytest.raises(RunDirError, match="neither resumable nor a finished, archived run"):
        evolve(None, run, resume=True, generations=8)


def test_unrecoverable_checkpoints_are_named(two_saves):
    from roadevo.errors import RunDirError

    run, _ = two_saves
    (run / "checkpoint.npz").write_bytes(b"PK\x03\x04 not really")
    (run / "checkpoint.prev.npz").write_bytes(b"")
    with pytest.raises(RunDirError, match=r"no usable checkpoint: .*checkpoint.npz: damaged checkpoint.*checkpoint.prev.npz: damaged"):
        evolve(None, run, resume=True)


def test_a_run_with_the_reversal_neuron_evolves_resumes_and_is_post_evaluated(tmp_path):
    """Beyond the paper: ``trial.reversal_neuron`` makes every genome 249 genes long, through
    evolution, resumption, the run directory and post-evaluation."""
    from roadevo.evaluation import postevaluation as pe
    from roadevo.evaluation.agents import load_agent, run_config

    reversing = {**SMALL, "trial": {**SMALL["trial"], "reversal_neuron": True}}
    evolve(config_from_dict({**reversing, "generations": 3}), tmp_path / "short")
    evolve(None, tmp_path / "short", resume=True, generations=6)
    evolve(config_from_dict(reversing), tmp_path / "long")
    assert deterministic_columns(tmp_path / "short") == deterministic_columns(tmp_path / "long")
    best = np.load(tmp_path / "long" / "best_genomes.npy")
    assert best.shape == (6, 249)
    evolve(config_from_dict(SMALL), tmp_path / "plain")
    assert deterministic_columns(tmp_path / "plain") != deterministic_columns(tmp_path / "long")
    agent = load_agent(tmp_path / "long", 5)
    assert agent.genome.shape == (249,) and run_config(agent).trial.reversal_neuron
    outcome = pe.evaluate_agents([agent], pe.test1_suite()[:2])
    assert outcome.steps.shape == (1, 2) and np.all(outcome.steps > 0)
    # a genome file carries no config: its length says whether it has the reversal neuron
    np.save(tmp_path / "g.npy", best[5])
    assert run_config(load_agent(tmp_path / "g.npy")).trial.reversal_neuron
    np.testing.assert_array_equal(pe.evaluate_agents([load_agent(tmp_path / "g.npy")], pe.test1_suite()[:2]).steps, outcome.steps)


def test_a_checkpoint_of_the_other_genome_length_is_refused(tmp_path):
    from roadevo.errors import RunDirError

    evolve(config_from_dict({**SMALL, "generations": 2}), tmp_path / "r")
    toml = (tmp_path / "r" / "config.toml").read_text()
    (tmp_path / "r" / "config.toml").write_text(toml.replace("[trial]\n", "[trial]\nreversal_neuron = true\n", 1)
                                                .replace("reversal_neuron = false\n", "", 1))
    with pytest.raises(RunDirError, match=r"checkpoint 'population' has shape \(8, 243\), expected \(8, 249\)"):
        evolve(None, tmp_path / "r", resume=True, generations=4)


def test_a_run_in_another_colour_space_evolves_and_its_perception_is_measured_in_camera_channels(tmp_path):
    from roadevo.evaluation import postevaluation as pe
    from roadevo.evaluation.agents import load_agent
    from roadevo.evaluation.perception import colour_strategy

    evolve(config_from_dict({**SMALL, "trial": {**SMALL["trial"], "colour_space": "ycbcr"}}), tmp_path / "ycbcr")
    evolve(config_from_dict(SMALL), tmp_path / "rgb")
    assert load_config(tmp_path / "ycbcr" / "config.toml").trial.colour_space == "ycbcr"
    assert deterministic_columns(tmp_path / "ycbcr") != deterministic_columns(tmp_path / "rgb")
    trials = pe.test1_suite()[:2]
    strategies = colour_strategy(load_agent(tmp_path / "ycbcr", 5), trials)
    assert all(np.isclose(sum(s.channel_weights), 1.0) and s.noise_weight == s.channel_weights[s.noise_channel]
               for s in strategies)


def test_each_session_that_evolves_a_run_records_its_machine(tmp_path, capsys):
    """provenance.json: one entry per session that adds generations (start, extension, the
    extension of an archived run after its re-evolution), none for a resume with nothing to do;
    an unreadable file is kept aside and a new one begun, without stopping the run."""
    import llvmlite.binding
    import numba

    import roadevo
    from roadevo.evolution.rundir import read_provenance

    run = tmp_path / "r"
    evolve(config_from_dict({**SMALL, "generations": 3}), run)
    (first,) = read_provenance(run)
    assert first["from_generation"] == 0 and first["roadevo"] == roadevo.__version__ and first["numba"] == numba.__version__
    assert first["llvm_cpu"] == llvmlite.binding.get_host_cpu_name() and first["cpu_vendor"] and first["started_utc"].endswith("+00:00")
    evolve(None, run, resume=True)
    assert len(read_provenance(run)) == 1  # finished: this session evolved nothing
    evolve(None, run, resume=True, generations=5)
    assert [s["from_generation"] for s in read_provenance(run)] == [0, 3]
    for name in ("checkpoint.npz", "checkpoint.prev.npz"):
        (run / name).unlink()
    evolve(None, run, resume=True, generations=6)  # archived: re-evolved to generation 5, then one new one
    assert [s["from_generation"] for s in read_provenance(run)] == [0, 3, 5]

    (run / "provenance.json").write_text("{not json")
    evolve(None, run, resume=True, generations=7)
    assert [s["from_generation"] for s in read_provenance(run)] == [6]
    assert (run / "provenance.damaged.json").read_text() == "{not json"
    assert "provenance.json: not a provenance file" in capsys.readouterr().err
    evolve(config_from_dict({**SMALL, "generations": 7}), tmp_path / "straight")
    assert deterministic_columns(run) == deterministic_columns(tmp_path / "straight")  # the record changed nothing


# --- one writer per run directory ----------------------------------------------------------------

def _hold_lock_in_another_process(run_dir: Path) -> subprocess.Popen:
    """A process that takes ``run_dir``'s lock and keeps it until it is killed."""
    ready = run_dir / "holder-ready"
    code = ("import sys, time; from pathlib import Path; from roadevo.evolution.rundir import run_lock\n"
            "with run_lock(sys.argv[1], create=False):\n    Path(sys.argv[2]).touch()\n    time.sleep(600)\n")
    holder = subprocess.Popen([sys.executable, "-c", code, str(run_dir), str(ready)])
    deadline = time.time() + 60
    while not ready.exists():
        assert holder.poll() is None and time.time() < deadline, "the lock holder did not start"
        time.sleep(0.02)
    ready.unlink()
    return holder


def _files(run_dir: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(run_dir.iterdir()) if p.is_file()}


def test_a_run_written_by_another_process_is_refused_untouched_and_free_once_it_dies(tmp_path):
    """The thirty-first session started a second campaign on a directory whose run was still
    being evolved; both wrote seed 205's checkpoints. Now the second is refused."""
    from roadevo.campaigns.multirun import PlannedRun, execute_run
    from roadevo.errors import RunDirError
    from roadevo.evolution.rundir import LOCK_FILE

    cfg = config_from_dict({**SMALL, "generations": 2})
    run_dir = tmp_path / "r"
    evolve(cfg, run_dir)
    assert not (run_dir / LOCK_FILE).exists()  # removed when the run is done
    holder = _hold_lock_in_another_process(run_dir)
    try:
        before = _files(run_dir)
        assert f"pid {holder.pid} on " in before[LOCK_FILE].decode()
        refused = f"another process is writing this run \\(pid {holder.pid} on "
        with pytest.raises(RunDirError, match=refused):
            evolve(None, run_dir, resume=True, generations=3)
        with pytest.raises(RunDirError, match=refused):
            evolve(cfg, tmp_path / "r")
        planned = PlannedRun(0, "r", cfg.seed, run_dir, config_to_dict(replace(cfg, generations=3)))
        with pytest.raises(RunDirError, match=refused):
            execute_run(planned, None, lambda *event: None)
        assert _files(run_dir) == before
    finally:
        holder.kill()
        holder.wait()
    assert (run_dir / LOCK_FILE).exists()  # left by the killed holder, no longer locked
    evolve(None, run_dir, resume=True, generations=3)
    assert len(deterministic_columns(run_dir)) == 3 and not (run_dir / LOCK_FILE).exists()


def test_the_lock_is_shared_by_nested_blocks_of_one_process(tmp_path):
    from roadevo.evolution.rundir import LOCK_FILE, run_lock

    with run_lock(tmp_path, create=True):
        with run_lock(tmp_path, create=True):
            assert (tmp_path / LOCK_FILE).exists()
        evolve(config_from_dict({**SMALL, "generations": 1}), tmp_path / "inner")  # another directory, its own lock
        assert (tmp_path / LOCK_FILE).exists()  # the outer block still holds it
    assert not (tmp_path / LOCK_FILE).exists()
