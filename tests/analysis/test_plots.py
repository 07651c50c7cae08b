"""`roadevo plot`: the figures are written, non-empty, and drawn from the right agent and trials."""

import numpy as np
import pytest
from PIL import Image

from roadevo.analysis import plots
from roadevo.cli.main import main
from roadevo.config import config_from_dict
from roadevo.evaluation import traces
from roadevo.evaluation.agents import load_agent
from roadevo.evolution.run import evolve
from roadevo.evolution.rundir import read_generations


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    d = tmp_path_factory.mktemp("runs")
    out = []
    for seed in (5, 6):
        run = d / f"seed-{seed}"
        evolve(config_from_dict({"seed": seed, "generations": 3, "ga": {"population": 6, "elites": 1, "parents": 3},
                                 "trial": {"max_steps": 30}}), run)
        out.append(run)
    return out


def assert_picture(path, min_size=(300, 200)):
    assert path.exists() and path.stat().st_size > 5000
    with Image.open(path) as im:
        assert im.size[0] >= min_size[0] and im.size[1] >= min_size[1]
        pixels = np.asarray(im.convert("L"), dtype=float)
    assert pixels.std() > 5  # something is drawn on the white


def test_plot_command_writes_fitness_and_colour_figures(runs, tmp_path, capsys):
    out = tmp_path / "plots"
    rc = main(["plot", *map(str, runs), "--out", str(out), "--what", "fitness,colour"])
    assert rc == 0
    printed = capsys.readouterr().out
    for name in ("fitness-curves.png", "colour-weights.png"):
        assert_picture(out / name)
        assert name in printed
    assert not (out / "test1-trajectories.png").exists()


def test_each_run_and_bad_options(runs, tmp_path, capsys):
    rc = main(["plot", *map(str, runs), "--out", str(tmp_path), "--what", "colour", "--each-run", "--steps", "20", "--quiet"])
    assert rc == 0
    for run in runs:
        assert_picture(tmp_path / f"colour-weights-{load_agent(run).label}.png")
    assert main(["plot", str(runs[0]), "--what", "fitness,histogram"]) == 2
    assert main(["plot", str(tmp_path / "nope"), "--what", "fitness"]) == 2
    assert "error" in capsys.readouterr().err


def test_best_agent_is_the_fittest_generation_of_the_fittest_run(runs):
    best = {r: max(row["best_fitness"] for row in read_generations(r)) for r in runs}
    top = max(runs, key=best.get)
    agent = plots.best_agent(runs)
    assert agent.run_dir == top
    assert agent.label == load_agent(top).label


def test_trajectory_sheet_is_written(runs, tmp_path, monkeypatch):
    # a few shapes and trials keep the test light: the full sheet builds 225 world maps (see the slow test)
    shapes, steps = traces.test1_shapes()
    few = [traces.Shape(s.name, s.road, s.environments[:: 7]) for s in shapes[::5]]
    monkeypatch.setattr(traces, "test1_shapes", lambda tile_angles="cumulative": (few, steps))
    path = plots.trajectories_figure(load_agent(runs[0]), tmp_path / "traj.png")
    assert_picture(path, (1500, 300))


@pytest.mark.slow
def test_full_trajectory_sheet_through_the_command(runs, tmp_path):
    assert main(["plot", str(runs[1]), "--out", str(tmp_path), "--what", "trajectories", "--quiet"]) == 0
    assert_picture(tmp_path / "test1-trajectories.png", (1500, 1000))


def test_colour_weights_name_the_components_of_the_runs_colour_space(runs, tmp_path, monkeypatch):
    """In RGB the weights are the channels' (legend 'α (red)', the noise channel's bar marked N);
    in a run mixing BT.601 components they are Y, Cb, Cr, and no bar is a camera channel to mark."""
    figures = []
    monkeypatch.setattr(plots, "_save", lambda fig, path, dpi=120: figures.append(fig) or path)
    ycbcr = tmp_path / "ycbcr"
    evolve(config_from_dict({"seed": 5, "generations": 2, "ga": {"population": 6, "elites": 1, "parents": 3},
                             "trial": {"max_steps": 30, "colour_space": "ycbcr"}}), ycbcr)
    for run in (runs[0], ycbcr):
        plots.colour_weights_figure(load_agent(run), tmp_path / "c.png", steps=20)
    (rgb_fig, ycbcr_fig) = figures

    def labels(fig):
        return [t.get_text() for t in fig.axes[0].get_legend().get_texts()]

    def marks(fig):
        return [t.get_text() for t in fig.axes[-1].texts]

    assert labels(rgb_fig) == ["α (red)", "β (green)", "γ (blue)"] and marks(rgb_fig) == ["N", "N", "N"]
    assert labels(ycbcr_fig) == ["α (Y)", "β (Cb)", "γ (Cr)"] and marks(ycbcr_fig) == []
    assert "ycbcr components Y, Cb, Cr" in ycbcr_fig.axes[-1].get_title()
