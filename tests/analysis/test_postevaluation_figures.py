import numpy as np
import pytest
from PIL import Image

from roadevo.analysis import figures, tables
from roadevo.errors import OutputError


def _assert_drawn(path, min_size=(300, 200)):
    assert path.stat().st_size > 0
    with Image.open(path) as im:
        assert im.format == "PNG"
        assert im.size[0] >= min_size[0] and im.size[1] >= min_size[1]
        pixels = np.asarray(im.convert("RGB"))
    assert len(np.unique(pixels.reshape(-1, 3), axis=0)) > 20  # bars, text and axes, not a blank page


def _figure4_rows(agents_and_rates):
    rows = []
    for agent, rate in agents_and_rates:
        for k, (scene, kind, value, heading) in enumerate(
            (s, kind, v, h) for s in (1, 2, 3) for kind, v in (("random", 20.0), ("bend", 30.0), ("straight", 0.0))
            for h in (-45.0, 0.0, 45.0)
        ):
            rows.append({"agent": agent, "scene": scene, "road_kind": kind, "bound_or_angle": value,
                         "heading": heading, "success": int((k * 7919 % 100) < 100 * rate)})
    return rows


def test_figure4_png(tmp_path):
    rows = _figure4_rows((("2-1834", 0.8), ("6-1802", 0.5)))
    data = tables.figure4_data(rows, ["2-1834", "6-1802"])
    figures.figure4(data, tmp_path / "f4.png")
    _assert_drawn(tmp_path / "f4.png")


def test_figure4_of_forty_runs_lays_out_without_a_warning(tmp_path):
    """The default's forty runs in one Figure 4: a legend inside the last panel outgrew it and
    matplotlib gave up its layout (a UserWarning, the labels cut)."""
    import warnings

    agents = [f"{200 + k}-{1000 + k}" for k in range(40)]
    data = tables.figure4_data(_figure4_rows((a, k / 40) for k, a in enumerate(agents)), agents)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        figures.figure4(data, tmp_path / "f4.png")
    _assert_drawn(tmp_path / "f4.png")


def test_figure6_png(tmp_path):
    rows = [{"agent": agent, "road_texture": a, "ground_texture": b, "success": int((i + j + n) % 3 != 0)}
            for n, agent in enumerate(("2", "6"))
            for i, a in enumerate(("grass", "sand", "asphalt2")) for j, b in enumerate(("grass", "sand", "asphalt2")) if a != b
            for _ in range(4)]
    data = tables.figure6_data(rows)
    assert len(data) == 6  # 3 unordered pairs x 2 agents
    figures.figure6(data, tmp_path / "f6.png")
    _assert_drawn(tmp_path / "f6.png")


def test_unwritable_figure_names_the_path(tmp_path):
    rows = [{"agent": "1", "road_texture": "grass", "ground_texture": "sand", "success": 1}]
    with pytest.raises(OutputError, match="nodir"):
        figures.figure6(tables.figure6_data(rows), tmp_path / "nodir" / "c.png")
