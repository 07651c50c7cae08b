import math
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from helpers import on_records_cpu, straight_driver_genome
from roadevo.config import ExperimentConfig, config_from_dict, config_to_toml
from roadevo.errors import RunDirError, UsageError
from roadevo.evaluation import postevaluation as pe
from roadevo.evaluation.agents import Agent
from roadevo.evolution.run import draw_environments
from roadevo.scene.scenes import colour_scene
from roadevo.scene.texture import TEXTURE_NAMES


def test_test1_suite_holds_exactly_the_papers_trials():
    trials = pe.test1_suite()
    assert len(trials) == 225
    assert [t.index for t in trials] == list(range(225))
    roads = {id(t.road): t for t in trials}
    assert len(roads) == 15
    shapes = Counter((t.road_kind, t.bound_or_angle, t.first) for t in roads.values())
    assert shapes == Counter(
        [("random", b, s) for b in (20.0, 30.0, 40.0, 50.0) for s in ("left", "right")]
        + [("bend", a, s) for a in (20.0, 30.0, 40.0) for s in ("left", "right")]
        + [("straight", 0.0, "")]
    )
    assert Counter(t.road_kind for t in trials) == {"random": 120, "bend": 90, "straight": 15}
    assert Counter(t.scene for t in trials) == {1: 75, 2: 75, 3: 75}
    assert Counter(t.heading_deg for t in trials) == {-45.0: 45, -22.5: 45, 0.0: 45, 22.5: 45, 45.0: 45}
    # every road shape is seen in every scene from every heading, once
    assert len({(id(t.road), t.scene, t.heading_deg) for t in trials}) == 225
    assert len({t.noise_seed for t in trials}) == 225
    for t in roads.values():
        assert t.road.n_tiles == 28
        assert t.road.length() == pytest.approx(28.35)
        assert t.road.tile_size == pytest.approx(1.40)


def test_test1_road_shapes_follow_their_kind():
    for kind, value, first, road in pe.test1_roads():
        turns = np.degrees(np.diff(road.headings))
        if kind == "straight":
            assert np.all(turns == 0)
            continue
        assert math.copysign(1, turns[0]) == (1 if first == "left" else -1)
        if kind == "bend":
            assert np.allclose(np.abs(turns), value)
            # the turn reverses once the corner since the last reversal reaches 110°
            runs = np.diff(np.flatnonzero(np.diff(np.sign(turns)) != 0))
            assert runs.size and np.all(runs == math.ceil(110 / value))
        else:
            assert np.all(np.abs(turns) <= value) and np.abs(turns).max() > value / 2


def test_suites_draw_their_random_roads_by_the_runs_reading_of_tile_angles():
    """Only the random roads change with ``environments.tile_angles``: same draws, same noise
    seeds, same bends and straight road, so the two readings' Test I scores compare trial by trial."""
    cumulative, absolute = pe.test1_suite(), pe.test1_suite(tile_angles="absolute")
    assert [t.columns() for t in cumulative] == [t.columns() for t in absolute]
    assert [t.noise_seed for t in cumulative] == [t.noise_seed for t in absolute]
    for c, a in zip(cumulative, absolute):
        if c.road_kind == "random":
            np.testing.assert_allclose(np.diff(c.road.headings), a.road.headings[1:], atol=1e-14)
            assert np.degrees(np.abs(a.road.headings)).max() <= c.bound_or_angle
        else:
            assert np.array_equal(c.road.centres, a.road.centres)
    for c, a in zip(pe.test2_suite(2), pe.test2_suite(2, tile_angles="absolute")):
        np.testing.assert_allclose(np.diff(c.road.headings), a.road.headings[1:], atol=1e-14)


def test_one_test_serves_runs_of_one_tile_angle_reading_only(tmp_path):
    agents = []
    for reading in ("cumulative", "absolute"):
        d = tmp_path / reading
        d.mkdir()
        (d / "config.toml").write_text(f'[environments]\ntile_angles = "{reading}"\n')
        agents.append(Agent(np.full(243, 0.5), f"{reading}-0", d, 0))
    assert pe.suite_tile_angles(agents[1:]) == "absolute"
    assert pe.suite_tile_angles([Agent(np.full(243, 0.5), "genome-file")]) == "cumulative"
    with pytest.raises(UsageError, match="cumulative-0: environments.tile_angles = 'cumulative'; absolute-0: 'absolute'"):
        pe.suite_tile_angles(agents)


def test_each_agent_is_tested_in_the_scene_contrast_of_its_own_run(tmp_path, monkeypatch):
    """Test I's colour scenes are those the run evolved in: agents of runs with another
    ``environments.scene_contrast`` are evaluated apart, each in its own."""
    agents = []
    for name, contrast in (("lab", 0.2), ("high", 0.6), ("high-too", 0.6)):
        d = tmp_path / name
        d.mkdir()
        (d / "config.toml").write_text(f"[environments]\nscene_contrast = {contrast}\n")
        agents.append(Agent(np.full(243, 0.5), f"{name}-0", d, 0))
    seen, real = [], pe.evaluate_genomes

    def spy(genomes, trials, *args, scene_contrast, **kwargs):
        seen.append((len(genomes), scene_contrast, trials[0].environment(0, scene_contrast).scene))
        return real(genomes, trials, *args, scene_contrast=scene_contrast, **kwargs)

    monkeypatch.setattr(pe, "evaluate_genomes", spy)
    trials = pe.test1_suite()[:1]
    pe.evaluate_agents(agents, trials)
    assert [(n, c) for n, c, _ in seen] == [(1, 0.2), (2, 0.6)]
    assert seen[1][2] is colour_scene(trials[0].scene, 0, 0.6) and seen[0][2] is colour_scene(trials[0].scene, 0, 0.2)
    seen.clear()
    pe.evaluate_agents(agents, trials, scene_contrast=0.4)  # one contrast asked for all: one group
    assert [(n, c) for n, c, _ in seen] == [(3, 0.4)] and seen[0][2] is colour_scene(trials[0].scene, 0, 0.4)


def test_test1_start_headings_are_relative_to_the_first_tile():
    trial = next(t for t in pe.test1_suite() if t.heading_deg == -22.5)
    env = trial.environment(texture_seed=0)
    assert env.start_heading == pytest.approx(trial.road.headings[0] + math.radians(-22.5))
    assert env.scene.name == f"scene{trial.scene}" and env.noise_seed == trial.noise_seed


def test_suites_are_fixed_by_their_seed_and_not_evolutions_roads():
    a, b, c = pe.test1_suite(), pe.test1_suite(), pe.test1_suite(seed=7)
    assert all(np.array_equal(x.road.centres, y.road.centres) and x.noise_seed == y.noise_seed for x, y in zip(a, b))
    assert not np.allclose(a[0].road.centres, c[0].road.centres)
    # the suite seed 2013 does not reuse the roads of an evolution run seeded 2013
    evolution = draw_environments(config_from_dict({"seed": pe.DEFAULT_SUITE_SEED}), 1)[0].road
    suite = pe.test2_suite(2)[0].road
    assert not np.allclose(evolution.centres, suite.centres)


def test_another_suite_seed_redraws_only_the_random_roads_and_the_noise():
    a, b = pe.test1_suite(), pe.test1_suite(seed=pe.DEFAULT_SUITE_SEED + 1)
    design = [(t.index, t.road_kind, t.bound_or_angle, t.first, t.scene, t.heading_deg) for t in a]
    assert [(t.index, t.road_kind, t.bound_or_angle, t.first, t.scene, t.heading_deg) for t in b] == design
    for x, y in zip(a, b):
        assert np.array_equal(x.road.centres, y.road.centres) == (x.road_kind != "random")
        assert x.noise_seed != y.noise_seed
    for bad in (-1, 2.0, "7", True):
        with pytest.raises(UsageError, match="suite seed: expected an integer >= 0"):
            pe.check_suite_seed(bad)
    assert pe.check_suite_seed(np.int64(5)) == 5


def test_test2_suite_holds_exactly_the_papers_trials():
    trials = pe.test2_suite()
    assert len(trials) == 2250
    pairs = Counter((t.road_texture, t.ground_texture) for t in trials)
    assert len(pairs) == 30 and set(pairs.values()) == {75}
    assert all(r != g for r, g in pairs) and {r for r, _ in pairs} == set(TEXTURE_NAMES)
    roads = {t.road_index: t.road for t in trials}
    assert len(roads) == 75 and all(r.n_tiles == 20 for r in roads.values())
    assert all(Counter(t.road_index for t in trials)[k] == 30 for k in roads)
    for t in trials:
        assert t.first == ("left" if t.road_index % 2 == 0 else "right")
        assert np.sign(np.diff(t.road.headings)[0]) == (1 if t.first == "left" else -1)
        assert np.abs(np.degrees(np.diff(t.road.headings))).max() <= 20
    env = trials[0].environment(texture_seed=0)
    assert env.start_heading == 0.0 and env.scene.noise_channel == -1
    assert len(pe.test2_suite(3)) == 90
    with pytest.raises(UsageError, match="at least one road"):
        pe.test2_suite(0)


def test_straight_driver_succeeds_on_the_straight_road_and_fails_on_40_degree_bends():
    trials = [t for t in pe.test1_suite() if t.heading_deg == 0 and (t.road_kind == "straight" or (t.road_kind == "bend" and t.bound_or_angle == 40))]
    assert len(trials) == 9
    out = pe.evaluate_genomes(straight_driver_genome(), trials, pe.postevaluation_settings(ExperimentConfig()), chunk=4)
    straight = np.array([t.road_kind == "straight" for t in trials])
    assert out.success.shape == (1, 9)
    assert out.success[0, straight].all() and not out.success[0, ~straight].any()
    assert np.all(out.traversed_pct[0, straight] == 100.0) and np.all(out.tiles_reached[0, straight] == 26)
    assert np.all(out.traversed_pct[0, ~straight] < 20.0)
    # at full speed (60 mm per step) the penultimate tile's circle, 26 × 1.05 − 0.6 m ahead, is ~445 steps away
    assert np.all((out.steps[0, straight] > 400) & (out.steps[0, straight] < 500))


def test_postevaluation_settings_keep_the_runs_perception():
    cfg = config_from_dict({"trial": {"perception": "grey", "max_steps": 30, "sensor_preset": "fast"}})
    s = pe.postevaluation_settings(cfg)
    assert (s.perception, s.max_steps, s.stop_at_penultimate, s.sensor_preset) == ("grey", 1000, True, "fast")
    assert pe.postevaluation_settings(cfg, sensor_preset="precise").sensor_preset == "precise"


def test_postevaluation_trials_last_200_seconds_whatever_the_control_step():
    paper = pe.postevaluation_settings(ExperimentConfig())
    fine = pe.postevaluation_settings(config_from_dict({"robot": {"step_s": 0.1}, "genes": {"tau": [0.1, 6.3]}}))
    assert (paper.max_steps, fine.max_steps) == (1000, 2000)
    assert paper.max_steps * 0.2 == fine.max_steps * 0.1 == pe.POSTEVAL_SECONDS
    assert pe.postevaluation_steps(0.25) == 800


def test_evaluate_agents_uses_each_runs_perception(tmp_path):
    # random genomes whose wheels depend on what they see, from two runs that differ only in
    # perception: each run's agents must get exactly the results of that perception
    genomes = np.random.default_rng(3).random((8, 243))
    trials = pe.test1_suite()[:5]
    agents = []
    for perception in ("dynamic", "grey"):
        d = tmp_path / perception
        d.mkdir()
        (d / "config.toml").write_text(f'[trial]\nperception = "{perception}"\n')
        agents += [Agent(g, f"{perception}-{k}", d, k) for k, g in enumerate(genomes)]
    both = pe.evaluate_agents(agents, trials)
    for k, perception in enumerate(("dynamic", "grey")):
        alone = pe.evaluate_genomes(genomes, trials, pe.postevaluation_settings(config_from_dict({"trial": {"perception": perception}})))
        assert np.array_equal(both.steps[8 * k : 8 * k + 8], alone.steps)
    assert not np.array_equal(both.steps[:8], both.steps[8:])


def _fake_run(d: Path, best_fitness: list[float], config: dict | None = None) -> np.ndarray:
    d.mkdir(parents=True)
    (d / "config.toml").write_text(config_to_toml(config_from_dict({"generations": len(best_fitness), **(config or {})})))
    cols = "generation,best_fitness,mean_fitness"
    lines = [cols] + [f"{g},{f!r},0.0" for g, f in enumerate(best_fitness)]
    (d / "generations.csv").write_text("\n".join(lines) + "\n")
    genomes = np.random.default_rng(len(best_fitness)).random((len(best_fitness), 243))
    np.save(d / "best_genomes.npy", genomes)
    return genomes


def test_select_test1_agents_takes_the_fittest_generations(tmp_path):
    genomes = _fake_run(tmp_path / "seed-2", [3.0, 9.0, float("nan"), 9.0, 1.0, 7.0])
    agents = pe.select_test1_agents(tmp_path / "seed-2", top=3)
    assert [a.label for a in agents] == ["2-1", "2-3", "2-5"]
    assert [a.generation for a in agents] == [1, 3, 5]
    assert np.array_equal(agents[2].genome, genomes[5])
    assert len(pe.select_test1_agents(tmp_path / "seed-2", top=100)) == 5  # NaN generation skipped
    with pytest.raises(UsageError, match="--top"):
        pe.select_test1_agents(tmp_path / "seed-2", top=0)
    _fake_run(tmp_path / "short", [1.0, 2.0])
    np.save(tmp_path / "short" / "best_genomes.npy", genomes[:1])
    with pytest.raises(RunDirError, match="2 rows but best_genomes.npy holds 1"):
        pe.select_test1_agents(tmp_path / "short")
    with pytest.raises(RunDirError, match="missing: no such run directory"):
        pe.select_test1_agents(tmp_path / "missing")


def test_select_test1_agents_of_a_late_worst_scene_blend_takes_the_blends_generations(tmp_path):
    # generations 0-2 ranked by equation 4, 3-5 by the blend (F' <= F): 9 and 8 do not compete with 4, 6, 5
    blend = {"fitness": {"worst_scene_weight": 0.5, "worst_scene_from_generation": 3}}
    _fake_run(tmp_path / "seed-2", [9.0, 8.0, 1.0, 4.0, 6.0, 5.0], blend)
    assert [a.generation for a in pe.select_test1_agents(tmp_path / "seed-2", top=2)] == [4, 5]
    rows = [{"generation": g, "best_fitness": f} for g, f in enumerate([9.0, 8.0, 1.0])]
    assert pe.generations_for_test1(rows, top=2, ranked_from=3) == [0, 1]  # a run stopped before its blend: all


def test_agent_specs(tmp_path):
    genomes = _fake_run(tmp_path / "seed-6", [1.0, 5.0, 2.0])
    assert pe.parse_agent_spec(str(tmp_path / "seed-6")).label == "6-1"
    a = pe.parse_agent_spec(f"{tmp_path / 'seed-6'}:2")
    assert a.label == "6-2" and np.array_equal(a.genome, genomes[2])
    np.save(tmp_path / "g.npy", genomes[0])
    assert pe.parse_agent_spec(str(tmp_path / "g.npy")).label == "g"
    with pytest.raises(UsageError, match="non-negative integer"):
        pe.parse_agent_spec(f"{tmp_path / 'seed-6'}:x")
    with pytest.raises(RunDirError, match="generation 9 not in the run"):
        pe.parse_agent_spec(f"{tmp_path / 'seed-6'}:9")
    with pytest.raises(UsageError, match="no such run directory or genome file"):
        pe.parse_agent_spec(str(tmp_path / "nope"))
    with pytest.raises(UsageError, match="both labelled '6-2'"):
        pe.check_unique_labels([a, pe.parse_agent_spec(f"{tmp_path / 'seed-6'}:2")])


RESULTS = Path(__file__).resolve().parents[2] / "docs" / "results"


@pytest.mark.slow
@pytest.mark.parametrize("run_dir, generation", [
    (RESULTS / "screen" / "runs" / "lab" / "seed-101", 1888),  # the lab reading's agent of docs/visualisation.md's second video
    (RESULTS / "lab-campaign" / "dynamic" / "seed-113", 1214),  # the lab reading's best Test I agent (archived run)
    (RESULTS / "sharp-roads-2000" / "sharp-roads-restart" / "seed-201", 1953),  # sharp-roads' best Test I agent
    # docs/results.md's best Test I agent; the repository keeps only its Test I generations' best genomes
    (RESULTS / "worst-scene-late-2000" / "worst-scene-late" / "seed-208", 1972),
    # the default's best Test I agent (at its scenes' H - L = 0.6) and the README's video frame
    (RESULTS / "default-more" / "default" / "seed-221", 1996),
])
def test_recorded_test1_of_the_best_lab_agents_is_reproduced(run_dir, generation):
    """Today's code gives the recorded Test I outcome of docs/results.md's best agents trial by
    trial, so the recorded Table 2 and Figure 4 still hold."""
    from roadevo.analysis.tables import read_trials_csv
    from roadevo.evaluation.agents import load_agent, run_label

    label = f"{run_label(run_dir)}-{generation}"
    recorded = [r for r in read_trials_csv(run_dir / "test1" / "test1.csv") if r["agent"] == label]
    assert len(recorded) == 225
    outcomes = pe.evaluate_agents([load_agent(run_dir, generation)], pe.test1_suite())
    assert [bool(r["success"]) for r in recorded] == outcomes.success[0].tolist()
    assert [r["tiles_reached"] for r in recorded] == outcomes.tiles_reached[0].tolist()
    if on_records_cpu():
        assert [r["steps"] for r in recorded] == outcomes.steps[0].tolist()
    else:  # helpers.RECORDS_CPU_VENDOR: a failed trial may end one step apart elsewhere
        steps = outcomes.steps[0].tolist()
        assert all(r["steps"] == n for r, n in zip(recorded, steps) if r["success"])
        assert all(abs(r["steps"] - n) <= 1 for r, n in zip(recorded, steps))


def test_traced_trials_give_evaluate_genomes_outcomes_and_the_columns_asked_for():
    from roadevo.trial.engine import TRACE_COLUMNS, TrialSettings

    trials = pe.test1_suite()[:25]  # two chunks of the default size, the second short
    settings = TrialSettings(max_steps=60, stop_at_penultimate=True)
    genome = straight_driver_genome()
    plain = pe.evaluate_genomes(genome, trials, settings)
    alpha = TRACE_COLUMNS.index("alpha")
    kept, steps, success = pe.traced_trials(genome, trials, settings, columns=[alpha])
    full, _, _ = pe.traced_trials(genome, trials, settings)
    assert kept.shape == (25, 60, 1) and full.shape == (25, 60, len(TRACE_COLUMNS))
    np.testing.assert_array_equal(steps, plain.steps[0])
    np.testing.assert_array_equal(success, plain.success[0])
    np.testing.assert_array_equal(kept[..., 0], full[..., alpha])
    assert all(np.isnan(kept[i, n:]).all() and np.isfinite(kept[i, :n]).all() for i, n in enumerate(steps))


def test_the_progress_bar_over_agents_ends_on_its_total_without_a_warning(tmp_path, monkeypatch):
    """Nine trials of one trial per chunk: summing ninths overshoots 1 by rounding
    (1.0000000000000002), which tqdm warns about; the bar must count whole agent-trials."""
    import warnings

    d = tmp_path / "run"
    d.mkdir()
    (d / "config.toml").write_text("")
    agents = [Agent(np.full(243, 0.5), f"run-{k}", d, k) for k in range(2)]
    trials = pe.test1_suite()[:9]
    shape = (len(agents), len(trials))

    def one_trial_a_chunk(genomes, trials, *args, on_chunk=None, **kwargs):
        for _ in trials:
            on_chunk(1)
        return pe.Outcomes(np.zeros(shape, bool), np.zeros(shape, np.int64), np.zeros(shape), np.zeros(shape, np.int64))

    monkeypatch.setattr(pe, "evaluate_genomes", one_trial_a_chunk)
    bars = []
    real_tqdm = pe.tqdm
    monkeypatch.setattr(pe, "tqdm", lambda *a, **k: bars.append(real_tqdm(*a, **k)) or bars[-1])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        pe.evaluate_agents(agents, trials, progress="Test I")
    assert bars[0].n == len(agents) == bars[0].total
