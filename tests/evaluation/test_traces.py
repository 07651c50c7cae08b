"""The traced trials behind the agent figures: the Test I road shapes are the post-evaluation suite's."""

import numpy as np

from roadevo.evaluation import postevaluation as pe
from roadevo.evaluation import traces


def test_test1_shapes_are_the_15_road_shapes():
    shapes, _ = traces.test1_shapes()
    assert len(shapes) == 15
    assert all(len(s.environments) == 15 for s in shapes)  # 3 scenes x 5 headings
    assert all(s.road.n_tiles == 28 for s in shapes)
    assert [s.name for s in shapes][-1] == "straight"


def test_test1_shapes_match_the_postevaluation_suite():
    shapes, max_steps = traces.test1_shapes()
    trials = pe.test1_suite()
    assert max_steps == pe.POSTEVAL_MAX_STEPS
    flat = [(s.road, env) for s in shapes for env in s.environments]
    assert len(flat) == len(trials)
    for (road, (scene, heading, seed)), t in zip(flat, trials):
        np.testing.assert_array_equal(road.centres, t.road.centres)
        assert (scene, heading, seed) == (t.scene, t.heading_deg, t.noise_seed)
