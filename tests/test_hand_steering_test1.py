"""experiments/hand_steering_test1.py: the hand-written ceiling of Test I drives through the real sensor."""

import numpy as np
import pytest

from helpers import load_experiment

pytest.importorskip("gymnasium")


def test_roadness_weights_follow_table_1():
    script = load_experiment("hand_steering_test1")
    np.testing.assert_array_equal(script.roadness_weights(1), [0.0, -1.0, 1.0])
    np.testing.assert_array_equal(script.roadness_weights(2), [1.0, 0.0, -1.0])
    np.testing.assert_array_equal(script.roadness_weights(3), [-1.0, 1.0, 0.0])


def test_rule_turns_towards_the_road():
    script = load_experiment("hand_steering_test1")
    rule = script.Rule(k_near=1.5, k_far=0.0, slow=0.8)
    weights = np.array([0.0, 1.0, 0.0])
    obs = np.zeros((25, 3))
    obs.reshape(5, 5, 3)[:, 0:2, 1] = 1.0  # road (high green) on the left
    left, right = rule.wheels(obs, weights)
    assert right > left


def test_the_scene_aware_rule_drives_the_30_degree_bends_and_a_fixed_mix_does_not():
    script = load_experiment("hand_steering_test1")
    suite = script.test1_suite()
    trials = [t for t in suite if t.road_kind == "bend" and t.bound_or_angle == 30.0 and t.heading_deg == 0.0]
    assert len(trials) == 6  # two bends (left, right) in three scenes
    rule = script.Rule(k_near=1.5, k_far=0.0, slow=0.8)
    aware = script.run_trials(rule, "scene-aware", trials)
    assert [r["success"] for r in aware] == [1] * 6
    fixed = script.run_trials(rule, "scene-3", trials)
    assert {r["scene"] for r in fixed if r["success"]} == {3}
