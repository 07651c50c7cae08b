"""`roadevo video`: the written files (frame count, size, motion), the trial it shows, the numbers it prints."""

import math

import numpy as np
import pytest

from helpers import straight_driver_genome
from roadevo._random import uniform_at_numpy
from roadevo.analysis import video
from roadevo.cli.main import main
from roadevo.config import config_from_dict
from roadevo.evaluation.replay import make_scene, read_trace
from roadevo.evaluation.trial_record import record_trial
from roadevo.evolution.run import evolve
from roadevo.scene.road import bend_road, save_road, straight_road
from roadevo.trial.engine import TRACE_COLUMNS, TrialSettings

iio = pytest.importorskip("imageio.v3")
pytest.importorskip("imageio_ffmpeg")

DPI = 30  # 480x270 frames: small and quick, still even-sized for H.264
W, H = 16 * DPI, 9 * DPI
COL = {c: i for i, c in enumerate(TRACE_COLUMNS)}


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("video")
    np.save(d / "straight.npy", straight_driver_genome())
    save_road(straight_road(12), d / "straight.json")
    save_road(bend_road(40.0, 12, "left"), d / "bend.json")  # the straight driver leaves this road
    run = d / "run"
    evolve(config_from_dict({"seed": 5, "generations": 2, "ga": {"population": 6, "elites": 1, "parents": 3},
                             "trial": {"max_steps": 30}}), run)
    return d, run


def read_frames(path):
    return iio.imread(path, index=None)[..., :3]


def load(path):
    from roadevo.scene.road import load_road

    return load_road(path)


def test_mp4_one_frame_per_step_and_frames_differ_where_the_robot_moves(files, tmp_path):
    d, _ = files
    out = tmp_path / "trial.mp4"
    rc = main(["video", str(d / "straight.npy"), "--road", str(d / "straight.json"), "--steps", "25", "--dpi", str(DPI),
               "--out", str(out), "--trace", str(tmp_path / "t.csv"), "--quiet"])
    assert rc == 0 and out.stat().st_size > 0
    frames = read_frames(out)
    assert frames.shape == (25, H, W, 3)
    # the robot drives all the time: its camera view and its close-up change at every step
    record = record_trial(np.load(d / "straight.npy"), make_scene(1), load(d / "straight.json"), steps=25)
    drawer = video.FrameDrawer(record, DPI)
    for box in (drawer.box_cam, drawer.box_follow):
        r0, r1, c0, c1 = box
        panel = frames[:, r0:r1, c0:c1].astype(float)
        step_change = np.abs(np.diff(panel, axis=0)).mean(axis=(1, 2, 3))
        assert np.all(step_change > 0.5), step_change
    # while the title bar stays put (only the codec's noise)
    title = frames[:, : int(0.05 * H)].astype(float)
    assert np.abs(np.diff(title, axis=0)).mean() < 2.0


def test_gif_every_k_keeps_the_last_step_and_marks_leaving_the_road(files, tmp_path):
    d, _ = files
    out = tmp_path / "trial.gif"
    rc = main(["video", str(d / "straight.npy"), "--road", str(d / "bend.json"), "--scene", "2", "--steps", "200",
               "--every", "4", "--dpi", str(DPI), "--out", str(out), "--trace", str(tmp_path / "t.csv"), "--quiet"])
    assert rc == 0
    trace = read_trace(tmp_path / "t.csv")
    n = trace.shape[0]
    assert trace[-1, COL["on_road"]] == 0 and n < 200  # it left the road, ending the trial
    expected = list(range(0, n, 4)) + ([n - 1] if (n - 1) % 4 else [])
    frames = read_frames(out)
    assert frames.shape == (len(expected), H, W, 3)
    # the frame of the step that leaves the road has the red border; the others do not
    red = lambda f: f[1, W // 2].astype(int)
    r, g, b = red(frames[-1])
    assert r > 180 and g < 110 and b < 130
    r, g, b = red(frames[-2])
    assert g > 200


def test_video_trace_is_the_replay_trace(files, tmp_path, capsys):
    d, run = files
    flags = ["--generation", "1", "--scene", "3", "--road-seed", "4", "--heading", "12.5", "--noise-seed", "9", "--steps", "20"]
    assert main(["replay", str(run), *flags, "--trace", str(tmp_path / "replay.csv")]) == 0
    assert main(["video", str(run), *flags, "--trace", str(tmp_path / "video.csv"), "--out", str(tmp_path / "v.mp4"),
                 "--dpi", str(DPI), "--quiet"]) == 0
    capsys.readouterr()
    assert (tmp_path / "video.csv").read_text() == (tmp_path / "replay.csv").read_text()
    assert read_frames(tmp_path / "v.mp4").shape[0] == read_trace(tmp_path / "video.csv").shape[0]


@pytest.mark.parametrize("road_file, heading", [("straight.json", 0.0), ("bend.json", 10.0)])
def test_running_fitness_ends_at_the_trial_fitness(files, road_file, heading):
    d, _ = files
    road = load(d / road_file)
    rec = record_trial(straight_driver_genome(), make_scene(1), road, heading, 120, 3)
    assert rec.fitness_so_far.shape == (rec.steps,)
    assert rec.fitness_so_far[-1] == pytest.approx(rec.summary["fitness"], rel=1e-12, abs=1e-9)
    if road_file == "bend.json":
        assert rec.leave_step == rec.steps - 1
        assert rec.fitness_so_far[-1] < rec.fitness_so_far[-2]  # λ drops from 1.2 to 1 on leaving
    else:
        assert rec.leave_step is None


def test_sensing_poses_and_raw_grids_are_what_the_controller_mixed(files):
    d, _ = files
    scene = make_scene(2)  # noise in green
    road = load(d / "straight.json")
    genome = np.random.default_rng(1).random(243)
    settings = TrialSettings()
    rec = record_trial(genome, scene, road, -15.0, 30, 77, settings)
    start = rec.sense_poses[0]
    assert start[0] == road.centres[0, 0] and start[1] == road.centres[0, 1]
    assert start[2] == road.headings[0] + math.radians(-15.0)
    np.testing.assert_array_equal(rec.sense_poses[1:], rec.trace[:-1, 1:4])
    raw = rec.raw_grids.copy()
    n = rec.steps
    noise = uniform_at_numpy(77, np.arange(n * 25)).reshape(n, 25)
    raw[:, :, scene.noise_channel] = noise
    abg = rec.trace[:, COL["alpha"] : COL["alpha"] + 3]
    mixed = np.einsum("tcj,tj->tc", raw, abg)
    np.testing.assert_allclose(mixed, rec.trace[:, COL["sensor_0"] :], atol=1e-12)


def test_frame_steps():
    assert video.frame_steps(10, 1).tolist() == list(range(10))
    assert video.frame_steps(10, 4).tolist() == [0, 4, 8, 9]
    assert video.frame_steps(9, 4).tolist() == [0, 4, 8]
    assert video.frame_steps(1, 5).tolist() == [0]


def test_still_frame_and_bad_options(files, tmp_path, capsys):
    d, _ = files
    still = tmp_path / "still.png"
    rc = main(["video", str(d / "straight.npy"), "--road", str(d / "straight.json"), "--steps", "6", "--every", "3",
               "--dpi", str(DPI), "--out", str(tmp_path / "v.gif"), "--still", str(still), "--still-step", "4", "--quiet"])
    assert rc == 0
    from PIL import Image

    assert Image.open(still).size == (W, H)
    assert read_frames(tmp_path / "v.gif").shape[0] == 3  # steps 0, 3, 5: the still's step 4 is not a video frame
    assert main(["video", str(d / "straight.npy"), "--out", str(tmp_path / "v.avi")]) == 2
    assert main(["video", str(d / "straight.npy"), "--out", str(tmp_path / "v.mp4"), "--every", "0"]) == 2
    assert main(["video", str(d / "straight.npy"), "--steps", "5", "--out", str(tmp_path / "v.mp4"), "--still",
                 str(still), "--still-step", "9"]) == 2
    assert "error" in capsys.readouterr().err



def test_a_reversing_network_is_shown_seeing_the_reversed_values(files):
    """With the reversal neuron firing (weights +10 over hidden neurons near 1), what the
    controller saw is 1 − the mix of the raw grids, and the frame's numbers say REVERSED."""
    d, _ = files
    scene = make_scene(2)
    genome = np.concatenate([straight_driver_genome(), np.ones(6)])
    settings = TrialSettings(reversal_neuron=True)
    rec = record_trial(genome, scene, load(d / "straight.json"), 0.0, 20, 77, settings)
    raw = rec.raw_grids.copy()
    raw[:, :, scene.noise_channel] = uniform_at_numpy(77, np.arange(rec.steps * 25)).reshape(rec.steps, 25)
    mixed = np.einsum("tcj,tj->tc", raw, rec.trace[:, COL["alpha"] : COL["alpha"] + 3])
    np.testing.assert_allclose(1.0 - mixed, rec.trace[:, COL["sensor_0"] :], atol=1e-12)
    drawer = video.FrameDrawer(rec, DPI)
    assert "REVERSED" in drawer._numbers(3, left=False)[6]
    plain = record_trial(straight_driver_genome(), scene, load(d / "straight.json"), 0.0, 20, 77, TrialSettings())
    assert "REVERSED" not in video.FrameDrawer(plain, DPI)._numbers(3, left=False)[6]


def test_the_weights_panel_names_the_components_of_the_runs_colour_space(files):
    """α, β, γ weigh R, G, B in the paper's space and the opponent axes RG, YB, I in that one."""
    d, _ = files
    road = load(d / "straight.json")

    def legend(settings):
        rec = record_trial(straight_driver_genome(), make_scene(1), road, 0.0, 10, 77, settings)
        return [t.get_text() for t in video.FrameDrawer(rec, DPI).ax_abg.get_legend().get_texts()]

    assert legend(TrialSettings()) == ["α (R)", "β (G)", "γ (B)"]
    assert legend(TrialSettings(colour_space="opponent")) == ["α (RG)", "β (YB)", "γ (I)"]
