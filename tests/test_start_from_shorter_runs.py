"""experiments/start_from_shorter_runs.py: a campaign started from shorter runs holds the runs
it would have evolved from scratch; a shorter run of another config, or one that the
campaign's restart setting would have restarted, is left alone."""

import dataclasses
import shutil

import tomli_w

from helpers import assert_same_run, load_experiment
from roadevo.campaigns.campaign import load_spec, run_campaign
from roadevo.campaigns.multirun import Backend
from roadevo.evolution.rundir import CHECKPOINT_FILE, read_generations
from roadevo.evolution.run import evolve
from roadevo.optim.restarts import RestartParams
from roadevo.trial.fitness import FitnessParams
from roadevo.api import resolve_config

BASE = {
    "generations": 5,
    "ga": {"population": 6, "elites": 1, "parents": 3},
    "environments": {"roads_per_generation": 1, "scenes": [1, 2], "tiles": 8},
    "trial": {"max_steps": 30},
    "run": {"checkpoint_seconds": 0.0},
    "optimizer": {"restart": {"after_flat_generations": 3}},
}


def write_spec(path, base=BASE):
    path.write_text(tomli_w.dumps({"campaign": {"seeds": [4, 5]}, "base": base, "variants": {"long": {}}}))
    return load_spec(path)


def shorter_runs(spec, root, **changes):
    """Each seed's run of the spec's config with 3 generations and no restarts (a screen's)."""
    for seed in spec.seeds:
        cfg = spec.run_config("long", seed)
        cfg = dataclasses.replace(cfg, generations=3, optimizer=dataclasses.replace(cfg.optimizer, restart=RestartParams()),
                                  **changes)
        evolve(cfg, root / f"seed-{seed}")
    return root


def test_a_campaign_started_from_shorter_runs_equals_one_evolved_from_scratch(tmp_path, capsys):
    script = load_experiment("start_from_shorter_runs")
    spec = write_spec(tmp_path / "spec.toml")
    screen = shorter_runs(spec, tmp_path / "screen")
    # checkpoints kept apart from the records, as for a committed screen
    kept = tmp_path / "kept"
    for seed in spec.seeds:
        (kept / f"seed-{seed}").mkdir(parents=True)
        shutil.move(screen / f"seed-{seed}" / CHECKPOINT_FILE, kept / f"seed-{seed}" / CHECKPOINT_FILE)
    args = [str(tmp_path / "spec.toml"), "--out", str(tmp_path / "started"), "--variant", "long",
            "--from", str(screen), "--checkpoints", str(kept)]
    assert script.main(args) == 0
    assert "2 run(s) started" in capsys.readouterr().out
    assert [len(read_generations(tmp_path / "started" / "long" / f"seed-{s}")) for s in spec.seeds] == [3, 3]

    run_campaign(spec, tmp_path / "started", Backend(workers=1, threads=1), quiet=True)
    run_campaign(spec, tmp_path / "scratch", Backend(workers=1, threads=1), quiet=True)
    for seed in spec.seeds:
        started = tmp_path / "started" / "long" / f"seed-{seed}"
        assert_same_run(started, tmp_path / "scratch" / "long" / f"seed-{seed}")
        # continued, not evolved again: the first generations keep the screen's wall-clock seconds
        seconds = lambda run: [r["seconds"] for r in read_generations(run)][:3]  # noqa: E731
        assert seconds(started) == seconds(screen / f"seed-{seed}")

    assert script.main(args) == 0  # a second call leaves started runs alone
    assert "holds files already" in capsys.readouterr().out


def test_a_shorter_run_of_another_config_is_refused_with_the_section(tmp_path, capsys):
    script = load_experiment("start_from_shorter_runs")
    spec = write_spec(tmp_path / "spec.toml")
    cfg = spec.run_config("long", 4)
    screen = shorter_runs(spec, tmp_path / "screen", ga=dataclasses.replace(cfg.ga, mutation_rate=0.2))
    assert script.main([str(tmp_path / "spec.toml"), "--out", str(tmp_path / "out"), "--variant", "long",
                        "--from", str(screen)]) == 0
    out = capsys.readouterr().out
    assert out.count("its config differs in ga") == 2 and "0 run(s) started" in out
    assert not (tmp_path / "out" / "long" / "seed-4").exists()


def test_a_run_the_campaign_would_have_restarted_is_refused():
    script = load_experiment("start_from_shorter_runs")
    restarting = RestartParams(after_flat_generations=2, flat_std=1e9)  # every generation is flat

    shorter = resolve_config(None, generations=3)
    planned = dataclasses.replace(shorter, generations=10,
                                  optimizer=dataclasses.replace(shorter.optimizer, restart=restarting))
    reasons = script.differences(planned, shorter, [5.0, 5.0, 5.0])
    assert reasons == ["the campaign's optimizer.restart restarts it after generations [1], its own after []"]
    calm = dataclasses.replace(planned, optimizer=dataclasses.replace(planned.optimizer,
                                                                      restart=RestartParams(after_flat_generations=2)))
    assert script.differences(calm, shorter, [5.0, 5.0, 5.0]) == []  # std 5 is not flat at the default 0.5
    assert "not fewer" in script.differences(shorter, shorter, [5.0, 5.0, 5.0])[0]


def test_a_worst_scene_blend_that_starts_after_the_shorter_runs_still_starts_from_them(tmp_path, capsys):
    script = load_experiment("start_from_shorter_runs")
    blended = {**BASE, "fitness": {"worst_scene_weight": 0.5, "worst_scene_from_generation": 3}}
    spec = write_spec(tmp_path / "spec.toml", blended)
    screen = shorter_runs(spec, tmp_path / "screen", fitness=FitnessParams())  # ranked by equation 4 throughout
    args = [str(tmp_path / "spec.toml"), "--out", str(tmp_path / "started"), "--variant", "long", "--from", str(screen)]
    assert script.main(args) == 0
    assert "2 run(s) started" in capsys.readouterr().out
    run_campaign(spec, tmp_path / "started", Backend(workers=1, threads=1), quiet=True)
    run_campaign(spec, tmp_path / "scratch", Backend(workers=1, threads=1), quiet=True)
    for seed in spec.seeds:
        assert_same_run(tmp_path / "started" / "long" / f"seed-{seed}", tmp_path / "scratch" / "long" / f"seed-{seed}")

    early = {**BASE, "fitness": {"worst_scene_weight": 0.5, "worst_scene_from_generation": 2}}
    planned = write_spec(tmp_path / "early.toml", early).run_config("long", 4)
    reasons = script.differences(planned, dataclasses.replace(planned, generations=3, fitness=FitnessParams()), [5.0] * 3)
    assert reasons == ["the campaign's fitness.worst_scene_weight ranks some of its generations otherwise than it was ranked"]
