"""Road geometry: golden values for a fixed seed, properties of every kind, the on-road test, files."""

import json
import math

import numpy as np
import pytest

from roadevo.errors import RoadFileError
from roadevo.scene.road import (
    ON_ROAD_RADIUS_M,
    Road,
    bend_road,
    load_road,
    on_road,
    random_road,
    road_from_dict,
    save_road,
    straight_road,
    tile_at,
)

STEP = 0.75 * 1.40


def test_random_road_golden_values():
    # Computed once from the implementation (seed 2024, 20 tiles, ±20°, first turn left);
    # any change to the generator or to how it consumes the stream changes them.
    road = random_road(np.random.default_rng(2024), 20, 20.0, "left")
    np.testing.assert_allclose(
        road.centres[:5],
        [[0.0, 0.0], [1.042099016211, 0.128567649164], [2.089013090931, 0.048125619391],
         [3.1160080714, -0.170463744694], [4.166007851358, -0.171143515331]],
        atol=1e-10,
    )
    np.testing.assert_allclose(
        np.degrees(road.headings[:5]), [0.0, 7.033253519251, -4.393818431218, -12.015737195951, -0.037093324957], atol=1e-9
    )


def test_same_seed_same_road_and_other_seed_other_road():
    a = random_road(np.random.default_rng(11), 20, 20.0, "left")
    b = random_road(np.random.default_rng(11), 20, 20.0, "left")
    c = random_road(np.random.default_rng(12), 20, 20.0, "left")
    assert np.array_equal(a.centres, b.centres) and np.array_equal(a.headings, b.headings)
    assert not np.allclose(a.headings, c.headings)


def _check_chain(road: Road):
    """Each tile sits one step ahead of the previous one along its own heading."""
    d = np.diff(road.centres, axis=0)
    np.testing.assert_allclose(np.hypot(d[:, 0], d[:, 1]), STEP, rtol=1e-12)
    np.testing.assert_allclose(np.arctan2(d[:, 1], d[:, 0]), np.angle(np.exp(1j * road.headings[1:])), atol=1e-12)
    assert road.centres[0].tolist() == [0.0, 0.0] and road.headings[0] == 0.0


@pytest.mark.parametrize("bound", [20.0, 30.0, 50.0])
@pytest.mark.parametrize("first", ["left", "right"])
def test_random_road_properties(bound, first):
    for seed in range(5):
        road = random_road(np.random.default_rng(seed), 20, bound, first)
        assert road.n_tiles == 20
        _check_chain(road)
        turns = np.degrees(np.diff(road.headings))
        assert np.all(np.abs(turns) <= bound + 1e-9)
        assert np.sign(turns[0]) == (1 if first == "left" else -1)
        # the bound is used, not just respected: turns spread over most of it
        assert np.max(np.abs(turns)) > 0.5 * bound


@pytest.mark.parametrize("angle", [20.0, 30.0, 40.0])
def test_bend_road_reverses_when_turn_reaches_110(angle):
    road = bend_road(angle, 28, "right")
    _check_chain(road)
    turns = np.degrees(np.diff(road.headings))
    np.testing.assert_allclose(np.abs(turns), angle)
    assert turns[0] < 0
    per_run = math.ceil(110.0 / angle - 1e-9)  # turns made before the accumulated turn reaches 110°
    signs = np.sign(turns)
    runs = np.flatnonzero(np.diff(signs)) + 1
    np.testing.assert_array_equal(runs, np.arange(per_run, turns.size, per_run))
    # the accumulated turn at each reversal is the first multiple of the angle >= 110°
    assert abs(turns[:per_run].sum()) >= 110.0 - 1e-9 > abs(turns[: per_run - 1].sum())


def test_straight_road():
    road = straight_road(10)
    _check_chain(road)
    np.testing.assert_allclose(road.centres[:, 1], 0.0)
    np.testing.assert_allclose(road.centres[:, 0], STEP * np.arange(10))
    assert np.all(road.headings == 0.0)
    assert road.n_tiles == 10 and road.penultimate_tile == 8  # the goal: the paper's penultimate of ten tiles


def test_on_road_circle_radius_and_tile_at():
    lone = Road(np.array([[0.0, 0.0], [50.0, 0.0]]), np.zeros(2))
    for angle in np.linspace(0, 2 * math.pi, 7):
        c, s = math.cos(angle), math.sin(angle)
        assert on_road(lone, 0.59 * c, 0.59 * s)
        assert not on_road(lone, 0.61 * c, 0.61 * s)
    assert ON_ROAD_RADIUS_M == 0.60
    road = straight_road(5)
    assert tile_at(road, 0.0, 0.0) == 0
    assert tile_at(road, 2 * STEP + 0.1, 0.3) == 2
    assert tile_at(road, 1.5 * STEP, 0.0) == 2  # in two circles: the farther tile along the road
    assert tile_at(road, 1.5 * STEP, 0.59) == -1  # between circles, off the road
    assert tile_at(road, -0.7, 0.0) == -1


def test_json_round_trip(tmp_path):
    road = random_road(np.random.default_rng(5), 20, 30.0, "right")
    path = tmp_path / "road.json"
    save_road(road, path)
    data = json.loads(path.read_text())
    assert data["tile_size"] == 1.4 and len(data["tiles"]) == 20
    assert set(data["tiles"][3]) == {"x", "y", "heading_deg"}
    back = load_road(path)
    np.testing.assert_allclose(back.centres, road.centres, atol=1e-12)
    np.testing.assert_allclose(back.headings, road.headings, atol=1e-12)
    assert back.tile_size == road.tile_size


def test_user_road_with_extra_keys():
    data = {"name": "mine", "tile_size": 1.0, "tiles": [{"x": 0, "y": 0, "heading_deg": 0, "note": "a"}, {"x": 1, "y": 0, "heading_deg": 90}]}
    road = road_from_dict(data)
    assert road.tile_size == 1.0 and road.headings[1] == pytest.approx(math.pi / 2)


@pytest.mark.parametrize(
    "content, field",
    [
        ('{"tile_size": 1.4}', "'tiles'"),
        ('{"tiles": [{"x": 0, "y": 0, "heading_deg": 0}]}', "'tiles'"),
        ('{"tiles": [{"x": 0, "y": 0, "heading_deg": 0}, {"x": "far", "y": 0, "heading_deg": 0}]}', "tiles[1].x"),
        ('{"tiles": [{"x": 0, "y": 0, "heading_deg": 0}, {"x": 1, "y": 0}]}', "tiles[1].heading_deg"),
        ('{"tile_size": -1, "tiles": []}', "'tile_size'"),
        ('[1, 2]', "JSON object"),
        ('{"tiles": [', "not valid JSON"),
    ],
)
def test_malformed_road_file_names_file_and_field(tmp_path, content, field):
    path = tmp_path / "bad.json"
    path.write_text(content)
    with pytest.raises(RoadFileError) as info:
        load_road(path)
    assert str(path) in str(info.value) and field in str(info.value)


def test_missing_road_file(tmp_path):
    with pytest.raises(RoadFileError, match="cannot read road file"):
        load_road(tmp_path / "nope.json")


def test_absolute_tile_angles_make_each_draw_the_tiles_heading():
    """The 'absolute' reading: the draw that turns a tile in the cumulative reading is its heading."""
    bound = 20.0
    draws = np.random.default_rng(2024).uniform(-math.radians(bound), math.radians(bound), size=19)
    draws[0] = abs(draws[0])  # first turn left
    road = random_road(np.random.default_rng(2024), 20, bound, "left", tile_angles="absolute")
    np.testing.assert_array_equal(road.headings, np.concatenate([[0.0], draws]))
    x = y = 0.0
    for k in range(1, 20):  # each tile one step ahead of the last along its own heading
        x, y = x + STEP * math.cos(draws[k - 1]), y + STEP * math.sin(draws[k - 1])
        np.testing.assert_allclose(road.centres[k], [x, y], atol=1e-12)
    cumulative = random_road(np.random.default_rng(2024), 20, bound, "left")
    np.testing.assert_allclose(np.diff(cumulative.headings), draws, atol=1e-15)  # the same numbers, read as turns
    assert np.degrees(np.abs(road.headings)).max() <= bound < np.degrees(np.abs(cumulative.headings)).max()


@pytest.mark.parametrize("first", ["left", "right"])
def test_absolute_roads_stay_within_the_bound_and_start_with_the_asked_bend(first):
    for seed in range(20):
        road = random_road(np.random.default_rng(seed), 20, 30.0, first, tile_angles="absolute")
        _check_chain(road)
        assert np.degrees(np.abs(road.headings)).max() <= 30.0
        assert np.sign(road.headings[1]) == (1.0 if first == "left" else -1.0)


def test_unknown_tile_angle_reading_is_refused():
    with pytest.raises(ValueError, match="tile_angles must be one of"):
        random_road(np.random.default_rng(0), 20, 20.0, "left", tile_angles="relative")
