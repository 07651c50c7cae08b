"""experiments/road_curl.py: the curl of hand-made roads, and its table."""

from pathlib import Path

import numpy as np
import pytest

from helpers import load_experiment

ROOT = Path(__file__).resolve().parents[1]


def test_a_straight_road_does_not_curl_and_a_hook_does():
    script = load_experiment("road_curl")
    assert script.curl(np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]])) == 1.0
    # out 3 m, then back 2 m beside itself: the farthest tile is (3, 0.5), the last (1, 0.5)
    hook = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [3.0, 0.0], [3.0, 0.5], [2.0, 0.5], [1.0, 0.5]])
    assert script.curl(hook) == pytest.approx(np.hypot(3.0, 0.5) / np.hypot(1.0, 0.5))


def test_the_table_has_a_row_per_config(capsys):
    script = load_experiment("road_curl")
    assert script.main([str(ROOT / "experiments" / "readings" / "lab.toml"), "--generations", "4", "--every", "2",
                        "--variant", "sharp", "environments.bound_deg=40.0"]) == 0
    out = capsys.readouterr().out
    assert "| base | 4 |" in out and "| sharp | 4 |" in out
    with pytest.raises(SystemExit, match="TABLE.FIELD=VALUE"):
        script.main([str(ROOT / "experiments" / "readings" / "lab.toml"), "--variant", "x", "bound=40"])
