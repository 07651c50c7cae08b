"""experiments/colour_perception.py: each run's agent comes from its own Test I, also when two
runs share a seed (a control beside the dynamic run)."""

import csv
from pathlib import Path

from helpers import load_experiment

RESULTS = Path(__file__).resolve().parents[1] / "docs" / "results"


def test_runs_of_one_seed_keep_their_own_agents_and_names(tmp_path):
    script = load_experiment("colour_perception")
    lab, grey = RESULTS / "screen" / "runs" / "lab" / "seed-101", RESULTS / "lab-controls" / "grey" / "seed-101"
    script.main([str(lab), str(grey), "--out", str(tmp_path)])
    with open(tmp_path / "perception.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert sorted({r["agent"] for r in rows}) == ["grey/101-1501", "lab/101-1888"]  # each run's best Test I agent
    grey_rows = [r for r in rows if r["agent"] == "grey/101-1501"]
    assert all(abs(float(r[c]) - 1 / 3) < 1e-3 for r in grey_rows for c in ("alpha", "beta", "gamma"))
    assert (tmp_path / "colour-over-time-lab-101-1888.png").exists() and (tmp_path / "colour-over-time-grey-101-1501.png").exists()
