"""experiments/component_contrast.py against Table 1 worked by hand."""

import pytest

from helpers import load_experiment


def test_rgb_channels_are_each_blind_in_one_scene_and_signed_axes_are_not(tmp_path, capsys):
    script = load_experiment("component_contrast")
    c = 0.6
    rgb = {row["component"]: row for row in script.component_contrasts("rgb", c)}
    # Table 1: road R, G, B = (N, L, H), (H, N, L), (L, H, N); the ground has H and L swapped
    assert [rgb["R"][f"scene{s}_contrast"] for s in (1, 2, 3)] == pytest.approx([0.0, c, -c])
    assert [rgb["R"][f"scene{s}_noise_share"] for s in (1, 2, 3)] == [1.0, 0.0, 0.0]
    assert not any(row["sees_every_scene"] for row in rgb.values())
    opponent = {row["component"]: row for row in script.component_contrasts("opponent", c)}
    # RG = (R - G) / 2: (0 + c) / 2, (c - 0) / 2, (-c - c) / 2; R and G each half of it
    assert [opponent["RG"][f"scene{s}_contrast"] for s in (1, 2, 3)] == pytest.approx([c / 2, c / 2, -c])
    assert [opponent["RG"][f"scene{s}_noise_share"] for s in (1, 2, 3)] == pytest.approx([0.5, 0.5, 0.0])
    assert opponent["RG"]["sees_every_scene"] and not opponent["I"]["sees_every_scene"]
    ycbcr = {row["component"]: row for row in script.component_contrasts("ycbcr", c)}
    # Cr = 0.5 R - 0.418688 G - 0.081312 B on scene 1's (0, -c, +c)
    assert ycbcr["Cr"]["scene1_contrast"] == pytest.approx(0.418688 * c - 0.081312 * c)
    assert ycbcr["Cr"]["scene3_noise_share"] == pytest.approx(0.081312)
    # sorted weights w1 >= w2 >= w3 keep min(w1 - w2, w2 - w3) of the contrast: at most 1/3 of it, at (2/3, 1/3, 0)
    mix, worst = script.best_fixed_rgb_mix(c)
    assert worst == pytest.approx(c / 3) and sorted(mix) == pytest.approx([0.0, 1 / 3, 2 / 3])
    assert script.main(["--contrast", "0.6", "--out", str(tmp_path)]) == 0
    assert "| opponent | RG | +0.300 (0.50) | +0.300 (0.50) | -0.600 (0.00) | yes |" in capsys.readouterr().out
    assert (tmp_path / "component-contrast.csv").read_text().startswith("colour_space,component,scene1_contrast")


def test_test2_pairs_are_the_palette_differences_in_each_component():
    from roadevo.scene.texture import PALETTES, TEXTURE_NAMES

    pairs = load_experiment("component_contrast").test2_pair_contrasts()
    assert len(pairs) == 15 and pairs[0]["pair"] == f"{TEXTURE_NAMES[0]}/{TEXTURE_NAMES[1]}"
    (r1, g1, b1), (r2, g2, b2) = PALETTES[TEXTURE_NAMES[0]][0], PALETTES[TEXTURE_NAMES[1]][0]
    assert pairs[0]["rgb_G"] == pytest.approx(g1 - g2)
    assert pairs[0]["opponent_RG"] == pytest.approx(((r1 - r2) - (g1 - g2)) / 2)
    assert pairs[0]["opponent_I"] == pytest.approx(((r1 - r2) + (g1 - g2) + (b1 - b2)) / 3)


def test_a_contrast_outside_0_1_is_refused(tmp_path):
    with pytest.raises(SystemExit, match=r"--contrast 1.5: expected H - L in \[0, 1\]"):
        load_experiment("component_contrast").main(["--contrast", "1.5", "--out", str(tmp_path)])
