"""experiments/test1_by_generation.py on hand-made Test I rows."""

import pytest

from helpers import load_experiment


def test_each_band_averages_its_agents_worst_scene():
    script = load_experiment("test1_by_generation")

    def trials(generation, wins_by_scene):
        return [{"agent": f"1-{generation}", "run": 1, "generation": generation, "scene": scene,
                 "success": int(k < wins), "tiles_traversed_pct": 0.0} for scene, wins in wins_by_scene.items() for k in range(4)]

    rows = trials(10, {1: 4, 2: 1, 3: 4}) + trials(1200, {1: 2, 2: 4, 3: 3}) + trials(1300, {1: 4, 2: 4, 3: 4})
    bands = script.worst_scene_by_band(rows)
    assert [b[0] for b in bands] == [(0, 1000), (1000, 1500)]  # empty bands are left out
    assert bands[0][1:] == (1, 25.0, 25.0)
    assert bands[1][1] == 2 and bands[1][2] == pytest.approx(75.0) and bands[1][3] == 100.0


def test_the_bands_reach_the_last_agent_of_a_longer_run():
    script = load_experiment("test1_by_generation")
    assert script.bands_to(1999) == [(0, 1000), (1000, 1500), (1500, 1800), (1800, 2000)]
    assert script.bands_to(3999)[-3:] == [(2500, 3000), (3000, 3500), (3500, 4000)]
    rows = [{"agent": f"1-{g}", "run": 1, "generation": g, "scene": scene, "success": 1, "tiles_traversed_pct": 100.0}
            for g in (1500, 3999) for scene in (1, 2, 3)]
    assert [b[0] for b in script.worst_scene_by_band(rows)] == [(1500, 1800), (3500, 4000)]
