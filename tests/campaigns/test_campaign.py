"""Campaigns: spec validation, local runs equal to single runs, resuming, refusing a changed
spec, damaged run directories, the aggregate. Ray: tests/campaigns/test_campaign_ray.py."""

import csv
import math
import shutil
import subprocess
import tomllib
from pathlib import Path

import pytest
import tomli_w

from helpers import assert_same_run, kill_9_mid_run, roadevo_command
from roadevo.campaigns.campaign import load_spec, mean_interval, run_campaign, spec_from_dict, variant_aggregate
from roadevo.campaigns.multirun import Backend
from roadevo.cli.main import main
from roadevo.config import config_from_dict
from roadevo.errors import CampaignError
from roadevo.evolution.run import evolve

BASE = {
    "generations": 3,
    "ga": {"population": 6, "elites": 1, "parents": 3},
    "environments": {"roads_per_generation": 1, "scenes": [1, 2], "tiles": 8},
    "trial": {"max_steps": 30},
    "run": {"checkpoint_seconds": 0.0},
}
SPEC = {"campaign": {"seeds": [4, 5]}, "base": BASE,
        "variants": {"dynamic": {}, "grey": {"trial": {"perception": "grey"}}}}


def write_spec(path: Path, spec: dict = SPEC) -> Path:
    path.write_text(tomli_w.dumps(spec))
    return path


@pytest.fixture(scope="module")
def single_runs(tmp_path_factory):
    """Each variant × seed evolved alone by ``evolve``, as ``roadevo evolve`` does."""
    root = tmp_path_factory.mktemp("single")
    spec = spec_from_dict(SPEC, "spec")
    for v in spec.variants:
        for s in spec.seeds:
            evolve(spec.run_config(v, s), root / v / f"seed-{s}")
    return root


@pytest.fixture(scope="module")
def local_campaign(tmp_path_factory):
    root = tmp_path_factory.mktemp("campaign")
    spec_file = write_spec(root / "spec.toml")
    run_campaign(load_spec(spec_file), root / "out", Backend(workers=2, threads=1), quiet=True)  # two spawned workers
    return spec_file, root / "out"


def test_local_campaign_equals_single_runs(local_campaign, single_runs):
    _, out = local_campaign
    for v in ("dynamic", "grey"):
        for s in (4, 5):
            assert_same_run(out / v / f"seed-{s}", single_runs / v / f"seed-{s}")
    assert {p.name for p in out.iterdir()} == {"campaign.toml", "dynamic", "grey", "runs.csv", "aggregate.csv", "aggregate.md", "aggregate.png"}
    rows = list(csv.DictReader(open(out / "aggregate.csv")))
    assert [(r["variant"], r["runs"], r["escaped"]) for r in rows] == [("dynamic", "2", "0"), ("grey", "2", "0")]
    assert "escaped the blind driver" in (out / "aggregate.md").read_text()


def test_rerun_skips_finished_runs_and_a_changed_spec_is_refused(local_campaign, tmp_path, capsys):
    spec_file, out = local_campaign
    before = {p: p.stat().st_mtime_ns for p in out.glob("*/seed-*/*")}
    assert main(["campaign", str(spec_file), "--out", str(out), "--workers", "1"]) == 0
    assert "4 of 4 runs finished already" in capsys.readouterr().out
    assert {p: p.stat().st_mtime_ns for p in out.glob("*/seed-*/*")} == before
    changed = {**SPEC, "campaign": {"seeds": [4, 5, 6]},
               "variants": {"dynamic": {}, "grey": {"trial": {"perception": "grey", "max_steps": 31}}}}
    assert main(["campaign", str(write_spec(tmp_path / "changed.toml", changed)), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "changed.toml no longer describes the campaign" in err and "(2 changes)" in err
    assert "seeds: was [4, 5], now [4, 5, 6]" in err and "variants.grey.trial.max_steps: was 30, now 31" in err


def test_a_saved_spec_from_before_a_config_field_existed_still_describes_its_campaign(tmp_path, capsys):
    """A field added to the config since (at its default, which keeps the old meaning) is no change."""
    spec = {**SPEC, "base": {**BASE, "generations": 2}, "variants": {"dynamic": {}}, "campaign": {"seeds": [4]}}
    spec_file, out = write_spec(tmp_path / "spec.toml", spec), tmp_path / "out"
    assert main(["campaign", str(spec_file), "--out", str(out), "--quiet"]) == 0
    saved = tomllib.loads((out / "campaign.toml").read_text())
    del saved["variants"]["dynamic"]["optimizer"]["restart"]  # as a spec saved before restarts existed
    (out / "campaign.toml").write_text(tomli_w.dumps(saved))
    assert main(["campaign", str(spec_file), "--out", str(out)]) == 0
    assert "1 of 1 runs finished already" in capsys.readouterr().out
    changed = {**spec, "base": {**BASE, "generations": 2, "optimizer": {"restart": {"after_flat_generations": 5}}}}
    assert main(["campaign", str(write_spec(tmp_path / "changed.toml", changed)), "--out", str(out), "--quiet"]) == 2
    assert "variants.dynamic.optimizer.restart.after_flat_generations: was 0, now 5" in capsys.readouterr().err
    # a saved spec that today's config cannot read is named, with the key at fault
    saved["variants"]["dynamic"]["trial"]["bogus"] = 1
    (out / "campaign.toml").write_text(tomli_w.dumps(saved))
    assert main(["campaign", str(spec_file), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "campaign.toml [variants.dynamic]" in err and "unknown key 'trial.bogus'" in err


def test_a_spec_that_extends_the_campaign_continues_its_runs(tmp_path, capsys):
    """More generations and more seeds continue the saved runs (an archived one by re-evolving
    it); the extended run equals one evolved straight to its length; stale post-steps move aside."""
    short = {**SPEC, "base": {**BASE, "generations": 2}, "variants": {"dynamic": {}}, "campaign": {"seeds": [4]}}
    out = tmp_path / "out"
    assert main(["campaign", str(write_spec(tmp_path / "short.toml", short)), "--out", str(out), "--quiet"]) == 0
    run = out / "dynamic" / "seed-4"
    for name in ("checkpoint.npz", "checkpoint.prev.npz"):  # archived, as committed results are
        (run / name).unlink()
    (run / "test1").mkdir()
    (run / "test1" / "postevaluation.json").write_text("{}")
    longer = {**short, "base": {**BASE, "generations": 4}, "campaign": {"seeds": [4, 5]}}
    assert main(["campaign", str(write_spec(tmp_path / "longer.toml", longer)), "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "extending the campaign" in printed and "variants.dynamic.generations: was 2, now 4" in printed
    for seed in (4, 5):
        evolve(config_from_dict({**BASE, "generations": 4, "seed": seed}), tmp_path / "alone" / f"seed-{seed}")
        assert_same_run(out / "dynamic" / f"seed-{seed}", tmp_path / "alone" / f"seed-{seed}")
    assert not (run / "test1").exists() and (run / "test1.gen-2" / "postevaluation.json").read_text() == "{}"
    assert "generations = 4" in (out / "campaign.toml").read_text()
    # shortening is not an extension
    assert main(["campaign", str(write_spec(tmp_path / "short.toml", short)), "--out", str(out), "--quiet"]) == 2
    assert "variants.dynamic.generations: was 4, now 2" in capsys.readouterr().err


def test_so_far_aggregates_only_the_finished_runs_and_changes_nothing(tmp_path, capsys):
    spec = {**SPEC, "base": {**BASE, "generations": 2}, "variants": {"dynamic": {}}}
    spec_file, out = write_spec(tmp_path / "spec.toml", spec), tmp_path / "out"
    assert main(["campaign", str(spec_file), "--out", str(out), "--so-far"]) == 2
    assert "holds no campaign.toml" in capsys.readouterr().err
    assert main(["campaign", str(spec_file), "--out", str(out), "--quiet"]) == 0
    run = out / "dynamic" / "seed-5"
    lines = (run / "generations.csv").read_text().splitlines(keepends=True)
    (run / "generations.csv").write_text("".join(lines[:-1]))  # seed 5 as if still running
    before = {p: p.stat().st_mtime_ns for p in out.glob("*/seed-*/*")}
    assert main(["campaign", str(spec_file), "--out", str(out), "--so-far"]) == 0
    assert "1 of 2 runs finished" in capsys.readouterr().out
    assert [(r["seed"], r["run_dir"]) for r in csv.DictReader(open(out / "so-far" / "runs.csv"))] == [("4", "../dynamic/seed-4")]
    assert {p: p.stat().st_mtime_ns for p in out.glob("*/seed-*/*")} == before
    other = write_spec(tmp_path / "other.toml", {**spec, "base": {**BASE, "generations": 3}})
    assert main(["campaign", str(other), "--out", str(out), "--so-far"]) == 2
    assert "is not the spec of the campaign" in capsys.readouterr().err


def test_seeds_run_part_of_a_campaign_and_the_rest_completes_it(tmp_path, single_runs, capsys):
    """--seeds: a campaign shared out in parts into one directory. Each part runs only its
    seeds' runs (every variant of them), bit for bit the single runs; the aggregate is of the
    runs finished so far until the last part, which writes the whole campaign's."""
    spec_file, out = write_spec(tmp_path / "spec.toml"), tmp_path / "out"
    assert main(["campaign", str(spec_file), "--out", str(out), "--seeds", "5", "--workers", "1", "--threads", "1"]) == 0
    printed = capsys.readouterr().out
    assert "the 2 runs of seed(s) 5 only" in printed
    assert not (out / "dynamic" / "seed-4").exists() and not (out / "grey" / "seed-4").exists()
    for v in ("dynamic", "grey"):
        assert_same_run(out / v / "seed-5", single_runs / v / "seed-5")
    assert not (out / "runs.csv").exists()
    assert (out / "so-far" / "aggregate.md").read_text().startswith("2 of 4 runs finished")
    assert [(r["variant"], r["seed"]) for r in csv.DictReader(open(out / "so-far" / "runs.csv"))] == [("dynamic", "5"), ("grey", "5")]
    result = run_campaign(load_spec(spec_file), out, Backend(workers=1, threads=1), quiet=True, seeds=[4])
    assert [s.seed for s in result.summaries["dynamic"]] == [4]
    for v in ("dynamic", "grey"):
        assert_same_run(out / v / "seed-4", single_runs / v / "seed-4")
    assert [(r["variant"], r["seed"]) for r in csv.DictReader(open(out / "runs.csv"))] == [
        ("dynamic", "4"), ("dynamic", "5"), ("grey", "4"), ("grey", "5")]

    assert main(["campaign", str(spec_file), "--out", str(out), "--seeds", "4-6"]) == 2
    assert "seed(s) 6 not among the campaign's seeds (4, 5)" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["campaign", str(spec_file), "--out", str(out), "--seeds", "5-4"])
    assert "argument --seeds: '5-4': the range ends before it starts" in capsys.readouterr().err
    assert main(["campaign", str(spec_file), "--out", str(out), "--seeds", "4", "--so-far"]) == 2
    assert "--so-far starts nothing" in capsys.readouterr().err


@pytest.mark.parametrize("spec, message", [
    ({**SPEC, "variants": {"grey": {"trial": {"perceptoin": "grey"}}}}, r"spec.toml \[variants.grey\]: unknown key 'trial.perceptoin'"),
    ({**SPEC, "variants": {"grey": {"trial": {"max_steps": 0}}}}, r"\[variants.grey\]: 'trial.max_steps' = 0 is out of range"),
    ({**SPEC, "variants": {"a": {"seed": 3}}}, r"\[variants.a\]: 'seed' is set per run by 'campaign.seeds'"),
    ({**SPEC, "variants": {}}, r"spec.toml: no variants"),
    ({**SPEC, "variants": {"a/b": {}}}, r"\[variants.a/b\]: a variant name must be a directory name"),
    ({**SPEC, "campaign": {"seeds": [1, 1]}}, r"'campaign.seeds' = \[1, 1\] repeats a seed"),
    ({**SPEC, "campaign": {"seeds": "1"}}, r"spec.toml: 'campaign.seeds' must be a list"),
    ({**SPEC, "post": {"test1_top": -1}}, r"'post.test1_top' = -1 must be >= 0"),
    ({**SPEC, "post": {"top": 1}}, r"spec.toml: unknown key 'post.top'"),
    ({**SPEC, "variant": {}}, r"spec.toml: unknown table or key 'variant'"),
    ({**SPEC, "campaign": {"seeds": [1], "base": "nowhere.toml"}}, r"nowhere.toml: cannot read the base config"),
])
def test_bad_specs_are_refused_naming_file_and_key(tmp_path, capsys, spec, message):
    import re

    path = write_spec(tmp_path / "spec.toml", spec)
    assert main(["campaign", str(path), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    assert re.search(message, capsys.readouterr().err)
    assert not (tmp_path / "out").exists()


def test_base_file_inline_base_and_variant_layer(tmp_path):
    (tmp_path / "base.toml").write_text('generations = 7\n[trial]\nmax_steps = 50\nperception = "grey"\n')
    spec = spec_from_dict({"campaign": {"base": "base.toml", "seeds": [2]}, "base": {"trial": {"max_steps": 60}},
                           "variants": {"a": {}, "b": {"trial": {"perception": "fixed"}}}}, "s", tmp_path)
    a, b = spec.run_config("a", 2), spec.run_config("b", 2)
    assert (a.generations, a.trial.max_steps, a.trial.perception, a.seed) == (7, 60, "grey", 2)
    assert (b.trial.max_steps, b.trial.perception) == (60, "fixed")


def test_damaged_run_directories_in_a_campaign(local_campaign, single_runs, tmp_path, capsys):
    spec_file, finished = local_campaign
    out = tmp_path / "out"
    shutil.copytree(finished, out)

    def drop_last_generation(run):
        lines = (run / "generations.csv").read_text().splitlines(keepends=True)
        (run / "generations.csv").write_text("".join(lines[:-1]))

    # truncated latest checkpoint: falls back to the previous one and ends identical
    trunc = out / "dynamic" / "seed-4"
    drop_last_generation(trunc)
    data = (trunc / "checkpoint.npz").read_bytes()
    (trunc / "checkpoint.npz").write_bytes(data[:100])
    # checkpoints gone but generations recorded: refused, named
    gone = out / "grey" / "seed-5"
    drop_last_generation(gone)
    (gone / "checkpoint.npz").unlink()
    (gone / "checkpoint.prev.npz").unlink()
    with pytest.raises(CampaignError) as e:
        run_campaign(load_spec(spec_file), out, Backend(workers=1), quiet=True)
    assert "1 of 4 runs failed (the others are complete)" in str(e.value)
    assert "grey/seed-5" in str(e.value) and "checkpoint.npz: missing, but generations.csv records 2 generations" in str(e.value)
    # said on stderr when it happened as well, quiet or not
    said = capsys.readouterr().err
    assert f"grey/seed-5 ({gone}) failed; the other runs go on: {gone / 'checkpoint.npz'}: missing" in said
    (trunc / "checkpoint.damaged.npz").unlink()
    assert_same_run(trunc, single_runs / "dynamic" / "seed-4")


@pytest.mark.slow
def test_killed_campaign_driver_reruns_to_identical_files(tmp_path, single_runs):
    spec = {**SPEC, "base": {**BASE, "generations": 30}, "variants": {"dynamic": {}}, "campaign": {"seeds": [4]}}
    spec_file = write_spec(tmp_path / "spec.toml", spec)
    cmd = roadevo_command("campaign", str(spec_file), "--out", str(tmp_path / "out"), "--workers", "1", "--quiet")
    run = tmp_path / "out" / "dynamic" / "seed-4"
    kill_9_mid_run(cmd, run, 30, after=3)
    subprocess.run(cmd, check=True, timeout=600)
    evolve(config_from_dict({**BASE, "generations": 30, "seed": 4}), tmp_path / "alone")
    assert_same_run(run, tmp_path / "alone")


def test_post_steps_and_aggregate_of_one_run(tmp_path):
    spec = {**SPEC, "base": {**BASE, "generations": 2}, "variants": {"dynamic": {}}, "campaign": {"seeds": [4]},
            "post": {"test1_top": 1, "test2_roads": 1}}
    out = tmp_path / "out"
    run_campaign(spec_from_dict(spec, "spec"), out, Backend(workers=1), quiet=True)
    run = out / "dynamic" / "seed-4"
    assert (run / "test1" / "table2.md").exists() and (run / "test2" / "figure6.png").exists()
    [row] = list(csv.DictReader(open(out / "runs.csv")))
    assert row["test1_trials"] == "225" and row["solves_all_scenes"] == "0" and row["escaped"] == "0"
    assert row["run_dir"] == "dynamic/seed-4"  # from runs.csv's folder: the tree reads the same elsewhere
    [agg] = list(csv.DictReader(open(out / "aggregate.csv")))
    assert agg["best_test1_run"] == "dynamic/seed-4" and agg["test1_runs"] == "1" and agg["solved"] == "0"
    assert (out / "aggregate.png").stat().st_size > 1000


def test_finished_runs_without_checkpoints_count_as_evolved(tmp_path, capsys):
    """Committed results drop their checkpoints: a rerun neither re-evolves such a run nor fails
    on it, and still computes a post-step that is missing."""
    spec = {**SPEC, "base": {**BASE, "generations": 2}, "variants": {"dynamic": {}}, "campaign": {"seeds": [4]},
            "post": {"test1_top": 1}}
    spec_file = write_spec(tmp_path / "spec.toml", spec)
    out = tmp_path / "out"
    assert main(["campaign", str(spec_file), "--out", str(out), "--workers", "1", "--quiet"]) == 0
    run = out / "dynamic" / "seed-4"
    for name in ("checkpoint.npz", "checkpoint.prev.npz"):
        (run / name).unlink(missing_ok=True)
    evolved = {name: (run / name).read_bytes() for name in ("generations.csv", "best_genomes.npy", "config.toml")}
    test1 = (run / "test1" / "test1.csv").read_text()
    assert main(["campaign", str(spec_file), "--out", str(out), "--workers", "1"]) == 0
    assert "1 of 1 runs finished already" in capsys.readouterr().out
    shutil.rmtree(run / "test1")
    assert main(["campaign", str(spec_file), "--out", str(out), "--workers", "1", "--quiet"]) == 0
    assert (run / "test1" / "test1.csv").read_text() == test1
    assert {name: (run / name).read_bytes() for name in evolved} == evolved and not (run / "checkpoint.npz").exists()
    # damaged records in an archived run: that run fails with its file named, the campaign reports it
    lines = (run / "generations.csv").read_text().splitlines()
    (run / "generations.csv").write_text("\n".join([lines[0], lines[2], lines[1]]) + "\n")
    assert main(["campaign", str(spec_file), "--out", str(out), "--workers", "1", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "1 of 1 runs failed" in err and "generations.csv: damaged" in err


def test_runs_start_seed_by_seed_across_variants(tmp_path):
    from roadevo.campaigns.campaign import campaign_plan

    plan, finished, done = campaign_plan(spec_from_dict(SPEC, "spec"), tmp_path / "out")
    assert [run.label for run in plan] == ["dynamic/seed-4", "grey/seed-4", "dynamic/seed-5", "grey/seed-5"]
    assert [run.index for run in plan] == [0, 1, 2, 3] and finished == set() and done == [0, 0, 0, 0]


def test_intervals_and_the_variant_aggregate():
    m, lo, hi = mean_interval([1.0, 2.0, 3.0])
    assert m == 2.0 and math.isclose(hi - m, 4.303 * 1 / math.sqrt(3), rel_tol=1e-6)
    assert math.isnan(mean_interval([5.0])[1])
    # two runs' best Test I far apart: the t interval runs past 0 and 100, the percentages cannot
    m, lo, hi = mean_interval([75.6, 48.0], bounds=(0.0, 100.0))
    assert m == pytest.approx(61.8) and (lo, hi) == (0.0, 100.0)
    assert mean_interval([75.6, 48.0])[1] < 0.0
    rows = [{"seed": s, "escaped": e, "follower": f, "test1_agent": "", "solves_all_scenes": ""}
            for s, e, f in [(1, 1, 1), (2, 1, 0), (3, 0, 0)]]
    agg = variant_aggregate("v", rows)
    assert (agg["escaped"], agg["followers"], agg["test1_runs"]) == (2, 1, 0)
    assert math.isclose(agg["escaped_pct"], 200 / 3) and 0 < agg["followers_lo"] < 100 / 3 < agg["followers_hi"]


def test_campaigns_doc_is_current():
    from roadevo.campaigns.campaign import update_docs

    doc = Path(__file__).resolve().parents[2] / "docs" / "campaigns.md"
    assert doc.read_text() == update_docs(doc), "regenerate: python -m roadevo.campaigns.campaign docs/campaigns.md"


def test_experiment_campaign_specs_are_valid():
    specs = sorted((Path(__file__).resolve().parents[2] / "experiments").glob("*.campaign.toml"))
    assert specs
    for path in specs:
        load_spec(path)


def test_help(capsys):
    with pytest.raises(SystemExit) as e:
        main(["campaign", "--help"])
    assert e.value.code == 0
    text = capsys.readouterr().out
    assert all(w in text for w in ["[variants.grey.trial]", "--ray", "--workers", "aggregate.md", "resumes"])


def test_sigterm_to_a_campaign_stops_its_workers_and_a_second_campaign_is_refused_meanwhile(tmp_path):
    """The thirty-first session SIGTERMed a background campaign: its driver died, its two
    workers went on, and a second campaign started on the directory wrote a run beside one.
    Now a second campaign is refused for the held runs, and SIGTERM takes the workers down too
    (each run's lock is free once the driver has exited)."""
    import signal
    import time

    from roadevo.errors import RunDirError
    from roadevo.evolution.rundir import LOCK_FILE, run_lock

    spec = {**SPEC, "base": {**BASE, "generations": 100_000, "run": {"checkpoint_seconds": 1.0}},
            "variants": {"dynamic": {}}}
    spec_file = write_spec(tmp_path / "c.toml", spec)
    out = tmp_path / "c"
    driver = subprocess.Popen(roadevo_command("campaign", str(spec_file), "--out", str(out), "--workers", "2",
                                              "--threads", "1", "--quiet"),
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    locks = [out / "dynamic" / f"seed-{s}" / LOCK_FILE for s in (4, 5)]
    deadline = time.time() + 120
    while not all(lock.exists() and lock.read_text() for lock in locks):
        assert driver.poll() is None and time.time() < deadline, "the campaign's workers did not start"
        time.sleep(0.05)
    try:
        second = subprocess.run(roadevo_command("campaign", str(spec_file), "--out", str(out), "--workers", "1", "--quiet"),
                                capture_output=True, text=True, timeout=120)
        assert second.returncode == 2
        assert "2 of 2 runs failed" in second.stderr  # each named when it fails and again at the end
        for seed in (4, 5):
            assert f"seed-{seed}: another process is writing this run (pid " in second.stderr
        for lock in locks:
            with pytest.raises(RunDirError, match="another process is writing this run"):
                with run_lock(lock.parent, create=True):
                    pass
    finally:
        driver.send_signal(signal.SIGTERM)
        _, stderr = driver.communicate(timeout=60)
    assert driver.returncode == 128 + signal.SIGTERM
    assert "terminated (SIGTERM)" in stderr
    for lock in locks:
        with run_lock(lock.parent, create=True):  # its worker is gone
            pass


@pytest.mark.parametrize("how", ["SIGKILL", "SIGTERM"])
def test_workers_end_with_their_driver_when_it_dies_without_cleaning_up(tmp_path, how):
    """A driver that dies without closing its pool (SIGKILL, as the out-of-memory killer sends;
    SIGTERM to a script that calls run_campaign, where roadevo installs no handler) used to
    leave its workers evolving their runs, orphaned. They now watch the driver and end with it:
    each run's lock is soon free."""
    import os
    import signal
    import sys
    import time

    from roadevo.errors import RunDirError
    from roadevo.evolution.rundir import LOCK_FILE, run_lock

    spec = {**SPEC, "base": {**BASE, "generations": 100_000, "run": {"checkpoint_seconds": 1.0}},
            "variants": {"dynamic": {}}}
    spec_file = write_spec(tmp_path / "c.toml", spec)
    out = tmp_path / "c"
    script = ("import sys\nfrom roadevo.campaigns.campaign import load_spec, run_campaign\n"
              "from roadevo.campaigns.multirun import Backend\n"
              "run_campaign(load_spec(sys.argv[1]), sys.argv[2], Backend(workers=2, threads=1), quiet=True)\n")
    log = (tmp_path / "driver.log").open("w")  # not a pipe: orphaned workers would hold it open
    driver = subprocess.Popen([sys.executable, "-c", script, str(spec_file), str(out)], stdout=log, stderr=log)
    locks = [out / "dynamic" / f"seed-{s}" / LOCK_FILE for s in (4, 5)]
    deadline = time.time() + 120
    try:
        while not all(lock.exists() and lock.read_text() for lock in locks):
            assert driver.poll() is None and time.time() < deadline, "the campaign's workers did not start"
            time.sleep(0.05)
    finally:
        driver.send_signal(getattr(signal, how))
        driver.wait(timeout=60)
        log.close()
    assert driver.returncode == -getattr(signal, how)  # died of the signal: nothing of it closed the pool
    holders = [int(lock.read_text().split()[1]) for lock in locks if lock.exists()]  # "pid N on HOST, since ..."
    try:
        for lock in locks:
            deadline = time.time() + 30
            while True:
                try:
                    with run_lock(lock.parent, create=True):
                        break
                except RunDirError:
                    assert time.time() < deadline, f"{lock.parent}: its worker outlived the driver"
                    time.sleep(0.2)
    finally:
        for pid in holders:  # on failure, leave no orphan evolving beside the rest of the tests
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
