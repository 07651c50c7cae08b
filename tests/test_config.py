import dataclasses
import tomllib
from pathlib import Path

import pytest

from roadevo.config import ExperimentConfig, config_from_dict, config_to_toml, load_config, load_configs
from roadevo.errors import ConfigError

READINGS = Path(__file__).parent.parent / "experiments" / "readings"


def test_default_is_the_paper():
    c = ExperimentConfig()
    assert (c.ga.population, c.ga.elites, c.ga.parents, c.generations) == (60, 3, 30, 2000)
    assert (c.ga.crossover_rate, c.ga.mutation_rate, c.ga.mutation_sigma) == (0.3, 0.05, 0.1)
    assert (c.trial.max_steps, c.fitness.distance_reward, c.fitness.normaliser_steps) == (180, 1000.0, 180)
    assert (c.fitness.first_tile_factor, c.fitness.stayed_on_road_factor) == (0.5, 1.2)
    assert (c.environments.roads_per_generation, c.environments.scenes, c.environments.tiles) == (2, (1, 2, 3), 20)
    assert (c.robot.max_wheel_speed_mm_s, c.robot.step_s, c.trial.on_road_radius_m) == (300.0, 0.2, 0.6)


def test_toml_round_trip(tmp_path):
    p = tmp_path / "c.toml"
    p.write_text(config_to_toml(ExperimentConfig()))
    assert load_config(p) == ExperimentConfig()
    assert "roadevo_version" in p.read_text()


@pytest.mark.parametrize(
    "data, key",
    [
        ({"ga": {"popsize": 10}}, "ga.popsize"),
        ({"generation": 10}, "generation"),
        ({"ga": {"population": "60"}}, "ga.population"),
        ({"ga": {"population": 6.5}}, "ga.population"),
        ({"ga": {"crossover_rate": 1.5}}, "ga.crossover_rate"),
        ({"trial": {"perception": "colour"}}, "trial.perception"),
        ({"trial": {"colour_space": "hsv"}}, "trial.colour_space"),
        ({"trial": {"reversal_neuron": 1}}, "trial.reversal_neuron"),
        ({"environments": {"scenes": [1, 4]}}, "environments.scenes[1]"),
        ({"ga": {"elites": 60}}, "ga.elites"),
        ({"genes": {"tau": [0.05, 10.0]}}, "genes.tau"),
        ({"ga": 3}, "ga"),
        ({"trial": {"max_steps": True}}, "trial.max_steps"),
    ],
)
def test_bad_configs_name_the_key(data, key):
    with pytest.raises(ConfigError) as e:
        config_from_dict(data, "my.toml")
    assert key in str(e.value) and "my.toml" in str(e.value)


def test_unreadable_and_malformed_files(tmp_path):
    with pytest.raises(ConfigError, match="cannot read"):
        load_config(tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("seed = = 3")
    with pytest.raises(ConfigError, match="bad.toml.*TOML"):
        load_config(bad)


def test_every_config_field_is_documented_and_docs_are_current():
    from pathlib import Path

    from roadevo.config import config_markdown, field_docs

    missing = [key for key, _, _, doc in field_docs(ExperimentConfig) if not doc]
    assert not missing, f"fields without a docstring: {missing}"
    doc = Path(__file__).resolve().parents[1] / "docs" / "configuration.md"
    assert doc.read_text() == config_markdown(), "regenerate: python -m roadevo.config > docs/configuration.md"


def test_legacy_one_range_keys_expand_to_every_layer():
    """Configs written before per-layer ranges (the recorded runs) load with the same meaning."""
    cfg = config_from_dict({"genes": {"weight": [-1.0, 1.0], "bias": [-2.0, 2.0]}})
    g = cfg.genes
    assert g.weight_input == g.weight_hidden == g.weight_output == (-1.0, 1.0)
    assert g.bias_input == g.bias_hidden == g.bias_output == (-2.0, 2.0)
    recorded = load_config(Path(__file__).parent.parent / "docs/results/runs/seed-6/config.toml")
    assert recorded.genes == load_config(READINGS / "first.toml").genes  # [-4, 4] everywhere: the first reading


def test_the_default_is_the_lab_reading_at_high_contrast_and_the_first_reading_one_file_away():
    """docs/paper-map.md, "Defaults": no config means the lab reading at the scene contrast 0.6,
    which the lab reading file sets to 0.2; every reading file is complete."""
    default, lab = config_from_dict({}), load_config(READINGS / "lab.toml")
    assert load_config(READINGS / "lab-high-contrast.toml") == default
    assert default.environments.scene_contrast == 0.6 and lab.environments.scene_contrast == 0.2
    assert dataclasses.replace(lab, environments=dataclasses.replace(lab.environments, scene_contrast=0.6)) == default
    first = load_config(READINGS / "first.toml")
    assert first.ga.selection == "linear-ranking" and first.genes.tau == (0.2, 100.0)
    assert first.genes.weight_input == first.genes.bias_hidden == (-4.0, 4.0)


def test_every_reading_file_writes_out_every_reading_option():
    """A reading must not depend on the package default: each file states every open point."""
    for path in sorted(READINGS.glob("*.toml")):
        data = tomllib.loads(path.read_text())
        assert set(data["genes"]) == {"weight_input", "weight_hidden", "weight_output", "bias_input", "bias_hidden",
                                      "bias_output", "tau", "gain"}, path.name
        assert "selection" in data["ga"] and "noise_amplitude" in data["trial"], path.name
        assert {"start_heading_deg", "tile_angles", "scene_contrast"} <= set(data["environments"]), path.name
    lab, heading_0 = load_config(READINGS / "lab.toml"), load_config(READINGS / "lab-heading-0.toml")
    assert heading_0.environments.start_heading_deg == 0.0 and lab.environments.start_heading_deg == 30.0
    assert dataclasses.replace(heading_0, environments=dataclasses.replace(heading_0.environments, start_heading_deg=30.0)) == lab


def test_the_lab_step_reading_is_the_lab_reading_at_a_0_1_s_step_over_the_same_36_s():
    lab, fine = load_config(READINGS / "lab.toml"), load_config(READINGS / "lab-step-0.1.toml")
    assert fine.robot.step_s == 0.1 and lab.robot.step_s == 0.2
    assert fine.trial.max_steps * fine.robot.step_s == lab.trial.max_steps * lab.robot.step_s == 36.0
    assert fine.fitness.normaliser_steps == fine.trial.max_steps == 360
    assert fine.genes.tau == (0.1, lab.genes.tau[1])  # the lab's whole 10^(-1 + 1.8 gene)
    assert dataclasses.replace(fine, robot=lab.robot, trial=lab.trial, fitness=lab.fitness,
                               genes=dataclasses.replace(fine.genes, tau=lab.genes.tau)) == lab


def test_the_absolute_tile_angle_reading_is_the_lab_reading_but_for_the_roads():
    lab, absolute = load_config(READINGS / "lab.toml"), load_config(READINGS / "lab-absolute-angles.toml")
    assert (lab.environments.tile_angles, absolute.environments.tile_angles) == ("cumulative", "absolute")
    assert dataclasses.replace(absolute, environments=lab.environments) == lab
    with pytest.raises(ConfigError, match="x.toml: 'environments.tile_angles' = 'relative' is not one of 'cumulative', 'absolute'"):
        config_from_dict({"environments": {"tile_angles": "relative"}}, "x.toml")


def test_the_high_contrast_reading_is_the_lab_reading_but_for_the_scenes_contrast():
    lab, high = load_config(READINGS / "lab.toml"), load_config(READINGS / "lab-high-contrast.toml")
    assert (lab.environments.scene_contrast, high.environments.scene_contrast) == (0.2, 0.6)
    assert dataclasses.replace(high, environments=lab.environments) == lab
    with pytest.raises(ConfigError, match="x.toml: 'environments.scene_contrast' = 1.5"):
        config_from_dict({"environments": {"scene_contrast": 1.5}}, "x.toml")


def test_legacy_and_per_layer_keys_together_are_refused():
    with pytest.raises(ConfigError, match="'genes.weight'.*'genes.weight_input'"):
        config_from_dict({"genes": {"weight": [-1.0, 1.0], "weight_input": [-8.0, 8.0]}}, "x.toml")


def test_reading_options_are_validated():
    with pytest.raises(ConfigError, match="x.toml: 'ga.selection' = 'tournament' is not one of"):
        config_from_dict({"ga": {"selection": "tournament"}}, "x.toml")
    with pytest.raises(ConfigError, match="'trial.noise_amplitude' = 1.5 is out of range"):
        config_from_dict({"trial": {"noise_amplitude": 1.5}}, "x.toml")
    with pytest.raises(ConfigError, match="'fitness.worst_scene_weight' = -0.1 is out of range"):
        config_from_dict({"fitness": {"worst_scene_weight": -0.1}}, "x.toml")
    with pytest.raises(ConfigError, match="'genes.bias_hidden' must be \\[low, high\\] with low <= high"):
        config_from_dict({"genes": {"bias_hidden": [5.0, -5.0]}}, "x.toml")


def test_config_files_are_laid_over_one_another_in_order(tmp_path):
    fixed = Path(__file__).parent.parent / "experiments" / "fixed-colour.toml"
    cfg = load_configs([READINGS / "first.toml", fixed])
    assert cfg.trial.perception == "fixed" and cfg.ga.selection == "linear-ranking"
    assert cfg.genes == load_config(READINGS / "first.toml").genes
    legacy = tmp_path / "legacy.toml"
    legacy.write_text('[genes]\nweight = [-1.0, 1.0]\n[ga]\npopulation = 30\n')
    later = load_configs([READINGS / "lab.toml", legacy])  # old one-range keys still mean every layer
    assert later.genes.weight_input == later.genes.weight_output == (-1.0, 1.0) and later.ga.population == 30
    assert later.genes.bias_hidden == (-5.0, 5.0) and later.ga.selection == "proportional-above-baseline"
    bad = tmp_path / "bad.toml"
    bad.write_text('[ga]\npopulaton = 30\n')
    with pytest.raises(ConfigError, match="bad.toml.*populaton"):
        load_configs([READINGS / "first.toml", bad])


def test_evolve_prints_the_layered_config(capsys):
    from roadevo.cli.main import main

    first, fixed = READINGS / "first.toml", Path(__file__).parent.parent / "experiments" / "fixed-colour.toml"
    assert main(["evolve", "--config", str(first), "--config", str(fixed), "--seed", "7", "--print-config"]) == 0
    printed = config_from_dict(tomllib.loads(capsys.readouterr().out))
    assert printed == dataclasses.replace(load_configs([first, fixed]), seed=7)
    assert printed.trial.perception == "fixed" and printed.genes.tau == (0.2, 100.0)


def test_a_saved_config_keeps_the_meaning_it_had_when_written():
    """Runs saved before 'ga.selection' existed bred by linear ranking; the new default must not
    change them (a --resume of such a run continues as it began)."""
    recorded = load_config(Path(__file__).parent.parent / "docs/results/runs/seed-6/config.toml")
    assert "selection" not in (Path(__file__).parent.parent / "docs/results/runs/seed-6/config.toml").read_text()
    assert recorded.ga.selection == "linear-ranking"
    assert recorded == dataclasses.replace(load_config(READINGS / "first.toml"), seed=6)
    # a partial, hand-written config without the key gets today's default
    assert config_from_dict({"ga": {"population": 30}}).ga.selection == "proportional-above-baseline"
    # and a saved config that names its selection keeps it
    saved = tomllib.loads(config_to_toml(ExperimentConfig()))
    assert "roadevo_version" in saved and config_from_dict(saved) == ExperimentConfig()


def test_a_saved_config_from_before_the_scene_contrast_field_keeps_the_contrast_it_ran_with(monkeypatch):
    """Runs saved before 'environments.scene_contrast' existed saw H - L = 0.2, whatever the
    field's default becomes."""
    import roadevo.config as config_module

    recorded = Path(__file__).parent.parent / "docs/results/runs/seed-6/config.toml"
    assert "scene_contrast" not in recorded.read_text()
    saved = tomllib.loads(recorded.read_text())
    assert config_module._in_todays_terms(saved, str(recorded))["environments"]["scene_contrast"] == 0.2
    monkeypatch.setattr(config_module, "SAVED_BEFORE_DEFAULT_CHANGED", {})  # without the entry, today's default
    assert "scene_contrast" not in config_module._in_todays_terms(saved, str(recorded))["environments"]
    # the entry fills saved configs only: a hand-written partial config gets today's default
    monkeypatch.setattr(config_module, "SAVED_BEFORE_DEFAULT_CHANGED", {("environments", "scene_contrast"): 0.5})
    assert load_config(recorded).environments.scene_contrast == 0.5
    assert config_from_dict({"environments": {"tiles": 20}}).environments.scene_contrast == ExperimentConfig().environments.scene_contrast != 0.5


def test_a_saved_config_laid_over_the_default_keeps_its_meaning():
    recorded = Path(__file__).parent.parent / "docs/results/runs/seed-6/config.toml"
    assert load_configs([recorded]) == load_config(recorded)
    assert load_configs([recorded]).ga.selection == "linear-ranking"


def _one_run_config_of_campaign(config_name: str, spec_name: str, variant: str):
    """experiments/CONFIG (one run's config), checked equal to every run of the campaign that it
    names, seed for seed, so that the two cannot drift apart."""
    from roadevo.campaigns.campaign import load_spec

    experiments = READINGS.parent
    spec = load_spec(experiments / spec_name)
    one_run = load_config(experiments / config_name)
    for seed in spec.seeds:
        assert spec.run_config(variant, seed) == dataclasses.replace(one_run, seed=seed)
    return one_run


def test_the_sharp_roads_config_is_the_sharp_roads_campaign_run():
    one_run = _one_run_config_of_campaign("sharp-roads.toml", "sharp-roads-2000.campaign.toml", "sharp-roads-restart")
    assert (one_run.environments.roads_per_generation, one_run.environments.bound_deg) == (4, 40.0)


def test_the_worst_scene_late_config_is_the_campaign_run_and_sharp_roads_but_for_the_blend():
    one_run = _one_run_config_of_campaign("worst-scene-late.toml", "worst-scene-late-2000.campaign.toml", "worst-scene-late")
    assert (one_run.fitness.worst_scene_weight, one_run.fitness.worst_scene_from_generation) == (0.5, 500)
    sharp = load_config(READINGS.parent / "sharp-roads.toml")
    assert dataclasses.replace(one_run, fitness=sharp.fitness) == sharp


def test_the_reliable_config_is_worst_scene_late_at_4000_generations():
    reliable = load_config(READINGS.parent / "reliable.toml")
    one_run = load_config(READINGS.parent / "worst-scene-late.toml")
    assert reliable.generations == 4000 and one_run.generations == 2000
    assert reliable == dataclasses.replace(one_run, generations=4000)


def test_the_reliable_confirmation_campaign_runs_the_reliable_config_on_seeds_that_did_not_choose_it():
    one_run = _one_run_config_of_campaign("reliable.toml", "reliable-confirm.campaign.toml", "reliable")
    from roadevo.campaigns.campaign import load_spec

    chose_the_length = set(load_spec(READINGS.parent / "worst-scene-late-4000.campaign.toml").seeds)
    confirming = load_spec(READINGS.parent / "reliable-confirm.campaign.toml").seeds
    assert one_run.generations == 4000 and len(confirming) == 10 and not chose_the_length & set(confirming)


def test_the_reliable_06_config_is_its_campaign_run_and_the_reliable_config_at_the_default_contrast():
    one_run = _one_run_config_of_campaign("reliable-0.6.toml", "reliable-0.6.campaign.toml", "reliable-0.6")
    reliable = load_config(READINGS.parent / "reliable.toml")
    default_contrast = ExperimentConfig().environments.scene_contrast
    assert reliable.environments.scene_contrast == 0.2 and one_run.environments.scene_contrast == default_contrast == 0.6
    assert one_run == dataclasses.replace(
        reliable, environments=dataclasses.replace(reliable.environments, scene_contrast=default_contrast))


def test_the_escape_blend_config_is_its_campaign_run_and_reliable_06_but_for_the_blend_start():
    one_run = _one_run_config_of_campaign("reliable-escape-blend.toml", "reliable-escape-blend.campaign.toml", "escape-blend")
    reliable_06 = load_config(READINGS.parent / "reliable-0.6.toml")
    assert (reliable_06.fitness.worst_scene_after_escape, reliable_06.fitness.worst_scene_from_generation) == (False, 500)
    assert (one_run.fitness.worst_scene_after_escape, one_run.fitness.worst_scene_from_generation) == (True, 0)
    assert one_run == dataclasses.replace(
        reliable_06, fitness=dataclasses.replace(reliable_06.fitness, worst_scene_after_escape=True, worst_scene_from_generation=0))


def test_the_first_reading_restart_campaign_runs_the_first_replication_but_for_restarts():
    """Paired by seed with docs/results/runs/seed-S: the same run but for the restarts."""
    from roadevo.campaigns.campaign import load_spec

    spec = load_spec(READINGS.parent / "first-restart-2000.campaign.toml")
    assert tuple(spec.seeds) == tuple(range(1, 11))
    for seed in spec.seeds:
        run = spec.run_config("first-restart", seed)
        recorded = load_config(Path(__file__).parent.parent / f"docs/results/runs/seed-{seed}/config.toml")
        assert recorded.optimizer.restart.after_flat_generations == 0
        assert run.optimizer.restart.after_flat_generations == 5
        assert run == dataclasses.replace(recorded, optimizer=run.optimizer)
        assert dataclasses.replace(run.optimizer, restart=recorded.optimizer.restart) == recorded.optimizer


def test_the_roads_4_campaign_runs_sharp_roads_but_for_the_bends():
    one_run = load_config(READINGS.parent / "sharp-roads.toml")
    from roadevo.campaigns.campaign import load_spec

    spec = load_spec(READINGS.parent / "roads-4-2000.campaign.toml")
    assert tuple(spec.seeds) == tuple(load_spec(READINGS.parent / "sharp-roads-2000.campaign.toml").seeds)
    for seed in spec.seeds:
        run = spec.run_config("roads-4-restart", seed)
        assert (run.environments.roads_per_generation, run.environments.bound_deg, one_run.environments.bound_deg) == (4, 20.0, 40.0)
        assert run == dataclasses.replace(
            one_run, seed=seed, environments=dataclasses.replace(one_run.environments, bound_deg=20.0))


def test_the_longer_worst_scene_late_campaigns_differ_from_their_config_only_in_generations():
    from roadevo.campaigns.campaign import load_spec

    one_run = load_config(READINGS.parent / "worst-scene-late.toml")
    for spec_name, variant, generations in [("worst-scene-late-more.campaign.toml", "worst-scene-late", 2000),
                                            ("worst-scene-late-3000.campaign.toml", "worst-scene-late-3000", 3000),
                                            ("worst-scene-late-4000.campaign.toml", "worst-scene-late-4000", 4000)]:
        spec = load_spec(READINGS.parent / spec_name)
        for seed in spec.seeds:
            assert spec.run_config(variant, seed) == dataclasses.replace(one_run, seed=seed, generations=generations)


def test_the_reliable_06_fixed_colour_control_runs_reliable_06_but_for_the_perception():
    """Paired by seed with reliable-0.6's first five runs: the same config but a mix held for life."""
    from roadevo.campaigns.campaign import load_spec

    reliable_06 = load_config(READINGS.parent / "reliable-0.6.toml")
    paired = load_spec(READINGS.parent / "reliable-0.6.campaign.toml").seeds
    spec = load_spec(READINGS.parent / "reliable-0.6-controls.campaign.toml")
    assert tuple(spec.seeds) == tuple(paired[:5])
    for seed in spec.seeds:
        run = spec.run_config("fixed", seed)
        assert (reliable_06.trial.perception, run.trial.perception) == ("dynamic", "fixed")
        assert run == dataclasses.replace(
            reliable_06, seed=seed, trial=dataclasses.replace(reliable_06.trial, perception="fixed"))


def test_the_reliable_fixed_colour_control_runs_the_reliable_config_but_for_the_perception():
    """Paired by seed with the reliable confirmation's first five runs, at H - L = 0.2."""
    from roadevo.campaigns.campaign import load_spec

    paired = load_spec(READINGS.parent / "reliable-confirm.campaign.toml")
    spec = load_spec(READINGS.parent / "reliable-controls.campaign.toml")
    assert tuple(spec.seeds) == tuple(paired.seeds[:5])
    for seed in spec.seeds:
        run, paired_run = spec.run_config("fixed", seed), paired.run_config("reliable", seed)
        assert (paired_run.trial.perception, run.trial.perception) == ("dynamic", "fixed")
        assert run.environments.scene_contrast == 0.2
        assert run == dataclasses.replace(paired_run, trial=dataclasses.replace(paired_run.trial, perception="fixed"))
