"""`roadevo road` and `roadevo render` through the command-line entry point."""

import argparse
import json

import numpy as np
import pytest
from PIL import Image

from roadevo.camera.render import grid_means, render
from roadevo.cli.main import build_parser, main
from roadevo.scene.road import load_road, random_road, save_road, straight_road
from roadevo.scene.scenes import colour_scene, texture_scene


def run(capsys, *argv):
    rc = main([str(a) for a in argv])
    out = capsys.readouterr()
    return rc, out.out, out.err


# --- roadevo road ---------------------------------------------------------------------------


def test_road_random_is_the_seeded_generator(tmp_path, capsys):
    path = tmp_path / "sub" / "road.json"
    rc, out, _ = run(capsys, "road", "--kind", "random", "--seed", 3, "--out", path)
    assert rc == 0 and "20 tiles" in out
    expected = random_road(np.random.default_rng(3), 20, 20.0, "left")
    road = load_road(path)
    np.testing.assert_allclose(road.centres, expected.centres, atol=1e-12)
    np.testing.assert_allclose(road.headings, expected.headings, atol=1e-12)


def test_road_random_options(tmp_path, capsys):
    path = tmp_path / "road.json"
    rc, _, _ = run(capsys, "road", "--kind", "random", "--bound", 45, "--tiles", 30, "--first", "right", "--seed", 9, "--out", path)
    assert rc == 0
    road = load_road(path)
    expected = random_road(np.random.default_rng(9), 30, 45.0, "right")
    np.testing.assert_allclose(road.headings, expected.headings, atol=1e-12)
    assert road.n_tiles == 30 and road.headings[1] < 0


def test_road_bend_and_straight(tmp_path, capsys):
    bend, straight = tmp_path / "bend.json", tmp_path / "straight.json"
    assert run(capsys, "road", "--kind", "bend", "--angle", 30, "--first", "right", "--tiles", 12, "--out", bend)[0] == 0
    turns = np.degrees(np.diff(load_road(bend).headings))
    np.testing.assert_allclose(turns, [-30] * 4 + [30] * 4 + [-30] * 3)
    assert run(capsys, "road", "--kind", "straight", "--out", straight)[0] == 0
    road = load_road(straight)
    assert road.n_tiles == 28 and np.all(road.headings == 0)


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--kind", "random"], "--seed is required"),
        (["--kind", "random", "--seed", "1", "--angle", "30"], "--angle does not apply to --kind random"),
        (["--kind", "bend", "--bound", "30"], "--bound does not apply to --kind bend"),
        (["--kind", "straight", "--first", "left"], "--first does not apply"),
        (["--kind", "straight", "--tiles", "1"], "--tiles must be at least 2"),
        (["--kind", "bend", "--angle", "-5"], "--angle must be"),
        (["--kind", "random", "--seed", "1", "--bound", "nan"], "--bound must be"),
    ],
)
def test_road_bad_options(tmp_path, capsys, argv, message):
    rc, _, err = run(capsys, "road", *argv, "--out", tmp_path / "r.json")
    assert rc != 0 and message in err
    assert not (tmp_path / "r.json").exists()


def test_road_unwritable_output(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("")
    rc, _, err = run(capsys, "road", "--kind", "straight", "--out", blocker / "road.json")
    assert rc != 0 and "cannot write road file" in err


# --- roadevo render -------------------------------------------------------------------------


def test_render_camera_image_and_grids(tmp_path, capsys):
    png, grid = tmp_path / "view.png", tmp_path / "grid.json"
    rc, out, _ = run(capsys, "render", "--scene", 2, "--road-seed", 3, "--pose", "1.0,0.2,10", "--out", png, "--grid-json", grid)
    assert rc == 0 and "max |reference - fast|" in out
    with Image.open(png) as im:
        assert im.size == (250, 200) and im.mode == "RGB"
        pixels = np.asarray(im, dtype=np.float64) / 255
    data = json.loads(grid.read_text())
    reference, fast = np.array(data["reference"]), np.array(data["fast"])
    assert reference.shape == fast.shape == (5, 5, 3)
    assert 0 <= reference.min() and reference.max() <= 1
    assert np.abs(reference - fast).max() <= 0.015
    # the grid is the mean of the written image, up to its 8-bit rounding, rows top to bottom
    np.testing.assert_allclose(grid_means(pixels[None])[0], reference, atol=0.5 / 255 + 1e-6)
    road = random_road(np.random.default_rng(3), 20, 20.0, "left")
    image = render(colour_scene(2), road, [[1.0, 0.2, np.radians(10)]])[0]
    np.testing.assert_array_equal(np.asarray(Image.open(png)), np.round(np.clip(image, 0, 1) * 255).astype(np.uint8))
    assert data["sensor_preset"] == "standard"  # evolution's sensor in the colour scenes


def test_render_a_colour_scene_at_another_contrast(tmp_path, capsys):
    png = tmp_path / "view.png"
    assert run(capsys, "render", "--scene", 2, "--scene-contrast", 0.6, "--road-seed", 3, "--pose", "1.0,0.2,10", "--out", png)[0] == 0
    road = random_road(np.random.default_rng(3), 20, 20.0, "left")
    image = render(colour_scene(2, 0, 0.6), road, [[1.0, 0.2, np.radians(10)]])[0]
    np.testing.assert_array_equal(np.asarray(Image.open(png)), np.round(np.clip(image, 0, 1) * 255).astype(np.uint8))


def test_render_grids_of_a_texture_scene_use_the_precise_sensor(tmp_path, capsys):
    grid = tmp_path / "grid.json"
    args = ["render", "--road-texture", "grass", "--ground-texture", "sand", "--road-seed", 4, "--pose", "2.0,0.3,-20", "--grid-json", grid]
    assert run(capsys, *args)[0] == 0
    precise = json.loads(grid.read_text())
    assert precise["sensor_preset"] == "precise"
    assert run(capsys, *args, "--sensor-preset", "fast")[0] == 0
    fast = json.loads(grid.read_text())
    assert fast["sensor_preset"] == "fast" and fast["reference"] == precise["reference"] and fast["fast"] != precise["fast"]
    assert precise["max_abs_difference"] <= 0.015


def test_render_texture_scene_from_files(tmp_path, capsys):
    road_file, tex, png = tmp_path / "road.json", tmp_path / "stripes.png", tmp_path / "view.png"
    save_road(straight_road(8), road_file)
    stripes = np.zeros((64, 64, 3), np.uint8)
    stripes[:, np.arange(64) % 16 < 4] = 255  # 16 cm wide white stripes every 64 cm (the ground tile is 2.56 m)
    Image.fromarray(stripes).save(tex)
    rc, _, _ = run(capsys, "render", "--road-texture", "sand", "--ground-texture", tex, "--road", road_file, "--pose=-0.5,0,0", "--out", png)
    assert rc == 0
    with Image.open(png) as im:
        pixels = np.asarray(im)
    expected = render(texture_scene("sand", str(tex)), straight_road(8), [[-0.5, 0.0, 0.0]])[0]
    np.testing.assert_array_equal(pixels, np.round(np.clip(expected, 0, 1) * 255).astype(np.uint8))
    # the striped ground shows at the left edge, beside the road: both white and black
    side = pixels[60:, :20, 2]
    assert side.max() > 200 and side.min() < 50


def test_render_top_down(tmp_path, capsys):
    road_file, png = tmp_path / "road.json", tmp_path / "top.png"
    save_road(straight_road(20), road_file)
    rc, _, _ = run(capsys, "render", "--scene", 1, "--road", road_file, "--top-down", "--annotate", "--pose", "2,0.3,20", "--out", png)
    assert rc == 0
    with Image.open(png) as im:
        width, height = im.size
    assert width > 1000 and width > 2 * height  # a 20 m road drawn to scale across the picture


def test_topdown_image_is_the_world_seen_from_above():
    from roadevo.analysis.topdown import topdown_image

    road = straight_road(6)
    img = topdown_image(colour_scene(3), road, margin_m=0.5)
    x0, x1, y0, y1 = img.extent
    assert x0 <= -0.7 - 0.5 and x1 >= road.centres[-1, 0] + 0.7 + 0.5 and y0 <= -1.2 and y1 >= 1.2
    assert img.rgb.shape[:2] == (round((y1 - y0) / img.metres_per_px), round((x1 - x0) / img.metres_per_px))
    centre_row, centre_col = round((y1 - 0.0) / img.metres_per_px), round((2.0 - x0) / img.metres_per_px)
    edge_row = round((y1 - 1.15) / img.metres_per_px)
    # scene 3: the road has H in green, the ground has it in red
    road_px, ground_px = img.rgb[centre_row, centre_col], img.rgb[edge_row, centre_col]
    assert road_px[1] > road_px[0] + 0.1 and ground_px[0] > ground_px[1] + 0.1


def test_render_gallery(tmp_path, capsys):
    road_file = tmp_path / "short.json"
    save_road(straight_road(3), road_file)
    rc, _, _ = run(capsys, "render", "--road", road_file, "--gallery", tmp_path / "gallery")
    assert rc == 0
    names = sorted(p.name for p in (tmp_path / "gallery").iterdir())
    for stem in ("scene1", "scene2", "scene3", "grass-on-sand", "sand-on-grass"):
        assert f"camera-{stem}.png" in names and f"topdown-{stem}.png" in names
    assert "camera-sheet.png" in names and "topdown-sheet.png" in names
    # every texture appears as a road and as a ground
    pairs = [n[len("camera-") : -len(".png")].split("-on-") for n in names if "-on-" in n and n.startswith("camera-")]
    from roadevo.scene.texture import TEXTURE_NAMES

    assert {r for r, _ in pairs} == set(TEXTURE_NAMES) == {g for _, g in pairs}
    with Image.open(tmp_path / "gallery" / "camera-scene2.png") as im:
        assert im.size == (250, 200)


def test_render_gallery_shows_the_colour_scenes_at_the_contrast_asked_for(tmp_path, capsys):
    road_file = tmp_path / "short.json"
    save_road(straight_road(3), road_file)
    for contrast in ("0.2", None):
        extra = ["--scene-contrast", contrast] if contrast else []
        assert run(capsys, "render", "--road", road_file, "--gallery", tmp_path / f"g-{contrast}", *extra)[0] == 0
    assert run(capsys, "render", "--road", road_file, "--scene", "2", "--scene-contrast", "0.2",
               "--out", tmp_path / "one.png")[0] == 0
    pixels = {}
    for name, path in (("0.2", tmp_path / "g-0.2" / "camera-scene2.png"), ("default", tmp_path / "g-None" / "camera-scene2.png"),
                       ("single", tmp_path / "one.png")):
        with Image.open(path) as im:
            pixels[name] = np.asarray(im).copy()
    assert np.array_equal(pixels["0.2"], pixels["single"])  # the gallery's scene 2 is `--scene 2` at that contrast
    assert not np.array_equal(pixels["0.2"], pixels["default"])
    for texture_view in ("camera-grass-on-sand.png",):  # the named textures do not depend on it
        with Image.open(tmp_path / "g-0.2" / texture_view) as a, Image.open(tmp_path / "g-None" / texture_view) as b:
            assert np.array_equal(np.asarray(a), np.asarray(b))


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--scene", "4"], "unknown scene '4'"),
        (["--scene", "two"], "--scene must be 1, 2 or 3"),
        (["--road-texture", "gravel", "--ground-texture", "grass"], "unknown texture 'gravel'"),
        (["--road-texture", "sand"], "--ground-texture is missing"),
        (["--scene", "1", "--ground-texture", "sand"], "not both"),
        (["--pose", "1,2"], "--pose must be X,Y,HEADING_DEG"),
        (["--pose", "a,b,c"], "--pose must be X,Y,HEADING_DEG"),
        (["--pose", "1,2,inf"], "--pose must be X,Y,HEADING_DEG"),
        (["--annotate"], "--annotate only applies to --top-down"),
        (["--road-texture", "sand", "--ground-texture", "grass", "--scene-contrast", "0.6"], "--scene-contrast applies to the colour scenes"),
        (["--scene-contrast", "1.5"], "scene contrast 1.5: expected H - L in [0, 1]"),
    ],
)
def test_render_bad_inputs(tmp_path, capsys, argv, message):
    png = tmp_path / "view.png"
    rc, _, err = run(capsys, "render", *argv, "--out", png)
    assert rc != 0 and message in err and err.startswith("roadevo render: error:")
    assert not png.exists()


def test_render_unreadable_texture_and_road_files(tmp_path, capsys):
    broken = tmp_path / "broken.png"
    broken.write_bytes(b"not an image")
    rc, _, err = run(capsys, "render", "--road-texture", broken, "--ground-texture", "grass", "--out", tmp_path / "a.png")
    assert rc != 0 and "broken.png" in err and "cannot read" in err
    road = tmp_path / "road.json"
    road.write_text('{"tile_size": 1.4, "tiles": [{"x": 0, "y": 0, "heading_deg": 0}, {"x": 1, "y": "?", "heading_deg": 0}]}')
    rc, _, err = run(capsys, "render", "--scene", 1, "--road", road, "--out", tmp_path / "b.png")
    assert rc != 0 and "road.json" in err and "tiles[1].y" in err
    rc, _, err = run(capsys, "render", "--scene", 1, "--road", tmp_path / "missing.json", "--out", tmp_path / "c.png")
    assert rc != 0 and "missing.json" in err


def test_render_needs_an_output(capsys):
    rc, _, err = run(capsys, "render", "--scene", 1)
    assert rc != 0 and "nothing to write" in err
    rc, _, err = run(capsys, "render", "--scene", 1, "--top-down")
    assert rc != 0 and "--top-down" in err


def test_render_unknown_image_format_and_unwritable_output(tmp_path, capsys):
    rc, _, err = run(capsys, "render", "--scene", 1, "--out", tmp_path / "view.nope")
    assert rc != 0 and "view.nope" in err and ".png" in err
    blocker = tmp_path / "file"
    blocker.write_text("")
    rc, _, err = run(capsys, "render", "--scene", 1, "--out", blocker / "view.png")
    assert rc != 0 and "view.png: cannot write" in err


@pytest.mark.parametrize("command", ["road", "render"])
def test_every_option_has_help(command, capsys):
    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    parser = sub.choices[command]
    for action in parser._actions:
        assert action.help and len(action.help) > 15, f"{command} {action.option_strings} has no help"
    with pytest.raises(SystemExit) as info:
        main([command, "--help"])
    assert info.value.code == 0
    text = capsys.readouterr().out
    assert "examples:" in text
    for action in parser._actions:
        for flag in action.option_strings:
            assert flag in text
