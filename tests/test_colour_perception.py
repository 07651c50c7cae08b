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


def test_a_run_in_another_colour_space_is_measured_and_its_components_named(tmp_path):
    from helpers import SMALL_RUN
    from roadevo.config import config_from_dict
    from roadevo.evolution.run import evolve

    script = load_experiment("colour_perception")
    run = tmp_path / "runs" / "seed-4"
    evolve(config_from_dict({**SMALL_RUN, "trial": {**SMALL_RUN["trial"], "colour_space": "ycbcr"}}), run)
    script.main([str(run), "--out", str(tmp_path / "out")])
    with open(tmp_path / "out" / "perception.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert [r["colour_space"] for r in rows] == ["ycbcr"] * 3
    # the informative channels' shares and the noise channel's add up to the whole mix
    for r in rows:
        shares = [float(part.split()[1]) for part in r["informative_weights"].split(" / ")]
        assert abs(sum(shares) + float(r["noise_weight"]) - 1.0) < 0.011
    assert "| α, β, γ weight |" in (tmp_path / "out" / "perception.md").read_text()
    assert "| Y Cb Cr |" in (tmp_path / "out" / "perception.md").read_text()
