"""Runs of every optimiser: bit-identical kill -9 + --resume, extension, and the run commands
(replay, test1, test2, plot, video) working on their run directories unchanged."""

import subprocess
from importlib.util import find_spec

import numpy as np
import pytest
import tomli_w

from helpers import assert_same_run, deterministic_columns, kill_9_mid_run, roadevo_command
from roadevo.cli.main import main
from roadevo.config import config_from_dict, load_config
from roadevo.evolution.run import evolve

OTHERS = [pytest.param("cma-es", marks=pytest.mark.skipif(find_spec("cmaes") is None, reason="needs cmaes")), "snes"]


def small(name: str, generations: int = 6) -> dict:
    return {
        "seed": 4,
        "generations": generations,
        "optimizer": {"name": name, "cma_es": {"population": 8}, "snes": {"population": 8}},
        "environments": {"roads_per_generation": 1, "scenes": [1, 2], "tiles": 8},
        "trial": {"max_steps": 40},
        "run": {"checkpoint_seconds": 0.0},
    }


@pytest.mark.parametrize("name", OTHERS)
def test_resume_extends_a_finished_run_like_a_longer_one(tmp_path, name):
    evolve(config_from_dict(small(name, 3)), tmp_path / "short")
    evolve(None, tmp_path / "short", resume=True, generations=6)
    evolve(config_from_dict(small(name)), tmp_path / "long")
    assert deterministic_columns(tmp_path / "short") == deterministic_columns(tmp_path / "long")
    assert np.array_equal(np.load(tmp_path / "short" / "best_genomes.npy"), np.load(tmp_path / "long" / "best_genomes.npy"))
    assert load_config(tmp_path / "long" / "config.toml").optimizer.name == name
    with np.load(tmp_path / "long" / "checkpoint.npz") as z:
        assert any(k.startswith("optimizer.") for k in z.files)


@pytest.mark.slow
@pytest.mark.parametrize("name", OTHERS)
def test_resume_after_kill_9_matches_uninterrupted_run(tmp_path, name):
    cfg_data = small(name, 40)
    cfg_file = tmp_path / "small.toml"
    cfg_file.write_text(tomli_w.dumps(cfg_data))
    evolve(config_from_dict(cfg_data), tmp_path / "straight")
    killed = tmp_path / "killed"
    kill_9_mid_run(roadevo_command("evolve", "--config", str(cfg_file), "--out", str(killed), "--quiet"), killed, 40, after=5)
    subprocess.run(roadevo_command("evolve", "--out", str(killed), "--resume", "--quiet"), check=True, timeout=600)
    assert_same_run(killed, tmp_path / "straight")
    with np.load(killed / "checkpoint.npz") as a, np.load(tmp_path / "straight" / "checkpoint.npz") as b:
        keys = [k for k in b.files if k.startswith("optimizer.")]
        assert keys and all(np.array_equal(a[k], b[k]) for k in keys if a[k].dtype != np.uint8)
    assert not list(killed.glob("*.tmp"))


@pytest.fixture(scope="module")
def snes_run(tmp_path_factory):
    run = tmp_path_factory.mktemp("runs") / "seed-4"
    evolve(config_from_dict({**small("snes", 2), "environments": {}, "trial": {"max_steps": 30}}), run)
    return run


def test_run_commands_work_on_an_optimizer_run(snes_run, tmp_path, capsys):
    assert main(["replay", str(snes_run), "--scene", "1", "--road-seed", "3", "--json"]) == 0
    assert '"fitness"' in capsys.readouterr().out
    assert main(["plot", str(snes_run), "--out", str(tmp_path / "plots"), "--what", "fitness,colour"]) == 0
    assert (tmp_path / "plots" / "fitness-curves.png").exists()
    assert main(["test1", str(snes_run), "--top", "1", "--out", str(tmp_path / "t1"), "--quiet"]) == 0
    assert (tmp_path / "t1" / "table2.md").exists()
    assert main(["test2", f"{snes_run}:1", "--roads", "1", "--out", str(tmp_path / "t2"), "--quiet"]) == 0
    assert (tmp_path / "t2" / "figure6.png").exists()


def test_video_works_on_an_optimizer_run(snes_run, tmp_path):
    pytest.importorskip("imageio.v3")
    pytest.importorskip("imageio_ffmpeg")
    out = tmp_path / "trial.gif"
    assert main(["video", str(snes_run), "--scene", "1", "--road-seed", "3", "--steps", "5", "--out", str(out)]) == 0
    assert out.exists() and out.stat().st_size > 0
