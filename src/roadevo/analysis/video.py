"""Trial videos: watch one trial of one agent, step by step, as the robot saw it.

A video is made from exactly the trial :func:`roadevo.evaluation.replay.replay` runs
(same engine, same seeds), then drawn frame by frame. Each frame shows one step ``t``:

* the camera image (reference renderer) at the pose the robot sensed from in step t,
  i.e. the pose *before* the step moved it (the start pose for t = 0);
* the 5×5 grid the controller saw, ``αR + βG + γB`` per cell (the trace's sensor
  columns, before the input gain and sigmoid);
* the raw R, G, B grid means from the fast sensor at that pose, *before* the scene's
  noise channel is replaced by per-cell uniform noise (the noise is what the mixed
  grid contains for that channel);
* α, β, γ used in step t as bars and as traces over the trial, and the two wheel speeds
  it commanded;
* a robot-centred close-up of the ground: the on-road circles, the start and penultimate
  tiles, the robot's body (a disc of ``robot.body_radius_m``) at the sensing pose with its
  heading and camera field of view, its trail, and the move of step t; and a map of the
  whole road with the trail;
* step, straight-line distance, tiles reached and the fitness the trial would score if
  it ended after step t (equation 5 from the trace, :func:`running_fitness`).

The step that takes the robot off the road is the trial's last; its frame is marked
(red border, "LEFT THE ROAD", a cross where the robot ended).

The trial is recorded by :mod:`roadevo.evaluation.trial_record` (:func:`record_trial`); this
module renders its camera frames and writes the file. A frame's layout (where each panel sits,
the Matplotlib parts drawn once) is :mod:`roadevo.analysis.video_layout`, its drawing
(blitting the artists that move, the pixel panels filled with NumPy and PIL)
:mod:`roadevo.analysis.video_drawing`. All camera images are rendered in batched
:func:`render` calls. .mp4 is written with imageio's ffmpeg plugin, .gif with Pillow.
"""

from __future__ import annotations

import importlib.util
import time
from pathlib import Path

import numpy as np

from roadevo.analysis.video_drawing import FrameDrawer
from roadevo.analysis.video_layout import DEFAULT_DPI, FIGSIZE_IN, GroundPicture, ground_picture
from roadevo.camera.render import render
from roadevo.errors import OptionalDependencyError, UsageError
from roadevo.evaluation.trial_record import TrialRecord

__all__ = ["DEFAULT_DPI", "FIGSIZE_IN", "FrameDrawer", "GroundPicture", "camera_frames", "frame_steps", "ground_picture",
           "save_frame", "write_video"]

RENDER_CHUNK = 256
"""Camera frames rendered per batched ``render()`` call (bounds the float32 buffer)."""
MP4_OUTPUT_PARAMS = ("-preset", "superfast", "-crf", "20")
"""x264 settings: a fast preset (encoding runs beside the drawing on the same cores), a quality
that keeps the small text of a frame sharp."""


def frame_steps(n_steps: int, every: int = 1) -> np.ndarray:
    """Steps shown: 0, K, 2K, … and always the last step (where a trial that leaves the road ends)."""
    if every < 1:
        raise ValueError(f"every must be >= 1, got {every}")
    if n_steps < 1:
        return np.zeros(0, np.int64)
    s = list(range(0, n_steps, every))
    if s[-1] != n_steps - 1:
        s.append(n_steps - 1)
    return np.array(s, np.int64)


def camera_frames(record: TrialRecord, steps: np.ndarray) -> np.ndarray:
    """Reference camera images (len(steps), h, w, 3) uint8 at the sensing poses of ``steps``."""
    cam = record.camera
    out = np.empty((len(steps), cam.height, cam.width, 3), np.uint8)
    for a in range(0, len(steps), RENDER_CHUNK):
        sel = steps[a : a + RENDER_CHUNK]
        imgs = render(record.scene, record.road, record.sense_poses[sel], cam)
        out[a : a + len(sel)] = np.clip(imgs * 255.0 + 0.5, 0, 255).astype(np.uint8)
    return out


# --- writing ------------------------------------------------------------------------------------


def _format(path: Path) -> str:
    ext = path.suffix.lower()
    if ext == ".mp4":
        return "mp4"
    if ext == ".gif":
        return "gif"
    raise UsageError(f"{path}: unknown video type {path.suffix!r}: expected .mp4 or .gif")


class _Mp4Writer:
    """H.264 through imageio's ffmpeg plugin, frame by frame."""

    def __init__(self, path: Path, fps: float):
        try:
            import imageio.v2 as iio

            if importlib.util.find_spec("imageio_ffmpeg") is None:  # the plugin that writes mp4
                raise ImportError("imageio-ffmpeg")
        except ImportError:
            raise OptionalDependencyError("writing mp4 needs imageio and imageio-ffmpeg: pip install 'roadevo[video]' (or write a .gif)") from None
        self._writer = iio.get_writer(path, format="FFMPEG", mode="I", fps=fps, codec="libx264", quality=None,
                                      pixelformat="yuv420p", macro_block_size=2, ffmpeg_log_level="error",
                                      output_params=list(MP4_OUTPUT_PARAMS))

    def append(self, frame: np.ndarray) -> None:
        self._writer.append_data(frame)

    def close(self, completed: bool) -> None:
        self._writer.close()


class _GifWriter:
    """Pillow: frames quantised as they come, the file written once all are in."""

    def __init__(self, path: Path, fps: float):
        self.path, self.fps, self.frames = path, fps, []

    def append(self, frame: np.ndarray) -> None:
        from PIL import Image

        self.frames.append(Image.fromarray(frame).quantize(colors=256, method=Image.Quantize.FASTOCTREE, dither=Image.Dither.NONE))

    def close(self, completed: bool) -> None:
        if completed:
            self.frames[0].save(self.path, save_all=True, append_images=self.frames[1:], duration=1000.0 / self.fps, loop=0,
                                optimize=False, disposal=1)


def _still_step(record: TrialRecord, still_step: int | None) -> int:
    s = record.steps // 2 if still_step is None else int(still_step)
    if not 0 <= s < record.steps:
        raise UsageError(f"--still-step {s} is outside the trial's steps 0..{record.steps - 1}")
    return s


def write_video(record: TrialRecord, path: str | Path, every: int = 1, fps: float = 10.0, dpi: int | None = None,
                progress: bool = True, still: str | Path | None = None, still_step: int | None = None) -> dict:
    """Write the trial as .mp4 (H.264 via imageio-ffmpeg) or .gif (Pillow): one frame per
    shown step (:func:`frame_steps`). ``still`` also writes the frame of ``still_step`` as PNG.
    Returns {frames, width, height, seconds, steps}."""
    from PIL import Image
    from tqdm import tqdm

    t0 = time.perf_counter()
    path = Path(path)
    fmt = _format(path)
    if not fps > 0 or every < 1:
        raise UsageError(f"--fps must be > 0 and --every >= 1, got {fps} and {every}")
    video_steps = frame_steps(record.steps, every)
    s = _still_step(record, still_step) if still is not None else None
    steps = video_steps if s is None or s in video_steps else np.unique(np.append(video_steps, s))
    images = camera_frames(record, steps)
    drawer = FrameDrawer(record, dpi or DEFAULT_DPI[fmt])
    width, height = drawer.size
    bar = tqdm(total=len(steps), unit="frame", desc=path.name, disable=not progress, dynamic_ncols=True, leave=False)
    in_video = set(video_steps.tolist())
    writer = _Mp4Writer(path, fps) if fmt == "mp4" else _GifWriter(path, fps)
    n_written = 0
    completed = False
    try:
        for k, t in enumerate(steps):
            frame = drawer.draw(int(t), images[k])
            if t == s:
                Image.fromarray(frame).save(still)
            if int(t) in in_video:
                writer.append(frame)
                n_written += 1
            bar.update(1)
        completed = True
    finally:
        bar.close()
        writer.close(completed)
    return {"frames": n_written, "width": width, "height": height, "steps": record.steps,
            "seconds": time.perf_counter() - t0}


def save_frame(record: TrialRecord, path: str | Path, step: int, dpi: int = DEFAULT_DPI["mp4"]) -> None:
    """One frame (the frame of ``step``) as an image file."""
    from PIL import Image

    images = camera_frames(record, np.array([step]))
    Image.fromarray(FrameDrawer(record, dpi).draw(int(step), images[0])).save(path)
