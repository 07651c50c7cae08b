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

Frames are composed on one Matplotlib figure: the static parts are drawn once and kept as
a background, and each frame restores it and redraws only the artists that change
(blitting); the pixel panels are filled with NumPy and the numbers written with PIL
(:class:`FrameDrawer`). All camera images are rendered in batched :func:`render` calls.
.mp4 is written with imageio's ffmpeg plugin, .gif with Pillow.
"""

from __future__ import annotations

import importlib.util
import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from roadevo.camera.camera import Camera, pixel_geometry
from roadevo.evolution.engine import TRACE_COLUMNS, TrialSettings
from roadevo.evolution.fitness import NONFINITE_TRIAL_FITNESS, trial_fitness, wheel_term
from roadevo.scene.road import Road
from roadevo.scene.scenes import CHANNELS, Scene

COL = {name: i for i, name in enumerate(TRACE_COLUMNS)}
SENSOR0 = COL["sensor_0"]
FIGSIZE_IN = (16.0, 9.0)
"""Frame size in inches; at the default 80 dpi a frame is 1280×720 pixels."""
DEFAULT_DPI = {"mp4": 80, "gif": 50}
RENDER_CHUNK = 256
"""Camera frames rendered per batched ``render()`` call (bounds the float32 buffer)."""
MP4_OUTPUT_PARAMS = ("-preset", "superfast", "-crf", "20")
"""x264 settings: a fast preset (encoding runs beside the drawing on the same cores), a quality
that keeps the small text of a frame sharp."""
CHANNEL_COLOURS = ("#e53935", "#43a047", "#1e88e5")
LEFT_ROAD_COLOUR = "#ff1744"


@dataclass(frozen=True, eq=False)
class TrialRecord:
    """One trial and everything a frame needs, per step t (arrays of length ``steps``)."""

    scene: Scene
    road: Road
    summary: dict
    trace: np.ndarray
    """The trace of :func:`replay` (steps, len(TRACE_COLUMNS)): the state *after* each step."""
    sense_poses: np.ndarray
    """(steps, 3) pose the robot sensed from in each step (before moving)."""
    raw_grids: np.ndarray
    """(steps, 25, 3) fast-sensor R, G, B means at ``sense_poses``, before the noise channel is replaced."""
    fitness_so_far: np.ndarray
    """(steps,) f_e of equation 5 had the trial ended after step t."""
    settings: TrialSettings
    heading_deg: float
    noise_seed: int
    label: str = ""
    road_name: str = ""
    camera: Camera = Camera()

    @property
    def steps(self) -> int:
        return int(self.trace.shape[0])

    @property
    def leave_step(self) -> int | None:
        """The step that took the robot off the road (the last one), or None."""
        off = np.flatnonzero(self.trace[:, COL["on_road"]] == 0)
        return int(off[0]) if off.size else None


def start_pose(road: Road, heading_deg: float) -> np.ndarray:
    """The start pose exactly as :func:`replay` builds it."""
    return np.array([road.centres[0, 0], road.centres[0, 1], road.headings[0] + math.radians(heading_deg)])


def sensing_poses(trace: np.ndarray, road: Road, heading_deg: float) -> np.ndarray:
    """Pose at the start of each step: the start pose, then the trace's pose after the step before.
    A non-finite pose (a trial stopped by a non-finite network) repeats the last finite one."""
    poses = np.empty((trace.shape[0], 3))
    poses[0] = start_pose(road, heading_deg)
    poses[1:] = trace[:-1, 1:4]
    for k in range(1, poses.shape[0]):
        if not np.all(np.isfinite(poses[k])):
            poses[k] = poses[k - 1]
    return poses


def running_fitness(trace: np.ndarray, road: Road, settings: TrialSettings = TrialSettings()) -> np.ndarray:
    """f_e (equation 5) the trial would score if it ended after each step: the wheel term summed
    so far, D_a from the pose after the step, η from the last on-road tile, λ = 1 from the step
    that leaves the road. The last value equals the trial's fitness."""
    f = settings.fitness
    s_max = settings.robot.max_wheel_speed_mm_s
    x0, y0 = road.centres[0]
    d_ref = math.hypot(*(road.centres[-1] - road.centres[0]))
    out = np.empty(trace.shape[0])
    wheel_sum = 0.0
    tile = 0
    for k, row in enumerate(trace):
        s_l, s_r = row[COL["s_left"]], row[COL["s_right"]]
        if not (math.isfinite(s_l) and math.isfinite(s_r) and math.isfinite(row[COL["x"]])):
            out[k:] = NONFINITE_TRIAL_FITNESS
            break
        wheel_sum += wheel_term(s_l, s_r, s_max)
        left = row[COL["on_road"]] == 0
        if not left:
            tile = int(row[COL["tile"]])
        ratio = math.hypot(row[COL["x"]] - x0, row[COL["y"]] - y0) / d_ref
        out[k] = trial_fitness(wheel_sum, ratio, tile == 0, left, f.distance_reward, float(f.normaliser_steps),
                               f.first_tile_factor, f.stayed_on_road_factor)
    return out


def raw_grids(scene: Scene, road: Road, poses: np.ndarray, settings: TrialSettings = TrialSettings(),
              camera: Camera = Camera()) -> np.ndarray:
    """Fast-sensor R, G, B cell means (n, 25, 3) at ``poses``, as the engine senses them before
    it replaces the noise channel."""
    from roadevo.camera.sensor import FastSensor, build_sensor_maps

    sensor = FastSensor(build_sensor_maps([(scene, road)], camera, settings.sensor_preset), [scene.sky], camera, settings.sensor_preset)
    return sensor.read(np.zeros(len(poses), np.int64), poses)


def record_trial(genome, scene: Scene, road: Road, heading_deg: float = 0.0, steps: int = 180, noise_seed: int = 0,
                 settings: TrialSettings = TrialSettings(), label: str = "", road_name: str = "",
                 camera: Camera = Camera()) -> TrialRecord:
    """Run the trial with :func:`replay` (with the run's camera) and gather what the frames show."""
    from roadevo.evaluation.replay import replay

    summary, trace = replay(genome, scene, road, heading_deg, steps, noise_seed, settings, camera)
    poses = sensing_poses(trace, road, heading_deg)
    return TrialRecord(scene, road, summary, trace, poses, raw_grids(scene, road, poses, settings, camera),
                       running_fitness(trace, road, settings), settings, float(heading_deg), int(noise_seed), label, road_name,
                       camera)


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
    from roadevo.camera.render import render

    cam = record.camera
    out = np.empty((len(steps), cam.height, cam.width, 3), np.uint8)
    for a in range(0, len(steps), RENDER_CHUNK):
        sel = steps[a : a + RENDER_CHUNK]
        imgs = render(record.scene, record.road, record.sense_poses[sel], cam)
        out[a : a + len(sel)] = np.clip(imgs * 255.0 + 0.5, 0, 255).astype(np.uint8)
    return out


# --- drawing ------------------------------------------------------------------------------------


def _tile_outline(road: Road, k: int) -> np.ndarray:
    half = 0.5 * road.tile_size
    c, s = math.cos(road.headings[k]), math.sin(road.headings[k])
    local = np.array([[-half, -half], [half, -half], [half, half], [-half, half], [-half, -half]])
    return road.centres[k] + local @ np.array([[c, s], [-s, c]])


@dataclass(frozen=True, eq=False)
class GroundPicture:
    """The road on its ground, north up (row 0 at ``extent[3]``), uint8 RGB."""

    rgb: np.ndarray
    extent: tuple[float, float, float, float]
    """(x_min, x_max, y_min, y_max) in metres."""
    metres_per_px: float


def ground_picture(scene: Scene, road: Road, margin_m: float = 1.5, metres_per_px: float = 0.02) -> GroundPicture:
    """The top-down picture of :mod:`roadevo.analysis.topdown` (read from the sensor's world map);
    if that module is unavailable, tiles drawn as flat polygons in the textures' mean colours."""
    try:
        from roadevo.analysis.topdown import topdown_image

        span = float(np.max(road.centres.max(axis=0) - road.centres.min(axis=0))) + 2 * (margin_m + road.tile_size)
        img = topdown_image(scene, road, margin_m=margin_m, max_px=max(256, int(math.ceil(span / metres_per_px)) + 8))
        rgb = np.clip(np.asarray(img.rgb) * 255.0 + 0.5, 0, 255).astype(np.uint8)
        return GroundPicture(rgb, tuple(float(v) for v in img.extent), float(img.metres_per_px))
    except (ImportError, AttributeError, TypeError):  # pragma: no cover - fallback while topdown changes
        from PIL import Image, ImageDraw

        lo = road.centres.min(axis=0) - road.tile_size - margin_m
        hi = road.centres.max(axis=0) + road.tile_size + margin_m
        w, h = (int(math.ceil(v)) for v in (hi - lo) / metres_per_px)
        mean = lambda tex: tuple(int(v) for v in np.clip(tex.rgba[..., :3].reshape(-1, 3).mean(axis=0) * 255, 0, 255))
        im = Image.new("RGB", (w, h), mean(scene.ground))
        d = ImageDraw.Draw(im)
        for k in range(road.n_tiles):
            o = _tile_outline(road, k)[:4]
            d.polygon([((x - lo[0]) / metres_per_px, (hi[1] - y) / metres_per_px) for x, y in o], fill=mean(scene.road))
        return GroundPicture(np.asarray(im), (lo[0], lo[0] + w * metres_per_px, hi[1] - h * metres_per_px, hi[1]), metres_per_px)


def _fov_points(camera: Camera, reach_m: float = 2.5) -> np.ndarray:
    """Robot-frame outline (4, 2) of the ground the camera sees up to ``reach_m`` ahead."""
    g = pixel_geometry(camera)
    pts = []
    for col in (0, camera.width - 1):
        ground = ~g.is_sky[:, col]
        gx, gy = g.ground_x[ground, col], g.ground_y[ground, col]
        near = int(np.argmin(gx))
        ok = np.flatnonzero(gx <= reach_m)
        far = int(ok[np.argmax(gx[ok])]) if ok.size else near
        pts.append(((gx[near], gy[near]), (gx[far], gy[far])))
    (ln, lf), (rn, rf) = pts
    return np.array([ln, lf, rf, rn])


def _rgb255(hex_colour: str) -> tuple[int, int, int]:
    return tuple(int(hex_colour[i : i + 2], 16) for i in (1, 3, 5))


class FrameDrawer:
    """One figure for a whole video. Matplotlib draws the layout once (axes, titles, legends,
    the full-trial traces, the whole-road map) and keeps it as a background; per frame it
    restores it and redraws only the few artists that move (blitting). The pixel panels
    (camera image, grids, the robot-centred close-up) are then filled with NumPy and the
    numbers and close-up overlays drawn with PIL, several times faster than Matplotlib text
    and image resampling. ``draw(t, image)`` returns the frame (H, W, 3) uint8."""

    FOLLOW_HALF_WIDTH_M = 3.0
    """The close-up spans 2 × this many metres across, centred on the robot."""

    def __init__(self, record: TrialRecord, dpi: int = DEFAULT_DPI["mp4"], ground: GroundPicture | None = None):
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
        from matplotlib.lines import Line2D
        from matplotlib.patches import Circle, Patch, Rectangle

        self.record = rec = record
        tr = rec.trace
        n = rec.steps
        cam = rec.camera
        self.dpi = dpi
        self.fig = fig = Figure(figsize=FIGSIZE_IN, dpi=dpi, facecolor="white")
        self.canvas = FigureCanvasAgg(fig)
        self.W, self.H = (int(round(v * dpi)) for v in FIGSIZE_IN)
        aspect = self.W / self.H
        self.ground = ground if ground is not None else ground_picture(rec.scene, rec.road)
        self.dynamic = []

        def dyn(artist):
            artist.set_animated(True)
            self.dynamic.append(artist)
            return artist

        noise = rec.scene.noise_channel
        noise_txt = f"noise in {CHANNELS[noise][0].upper()}" if noise >= 0 else "no noise channel"
        who = f"agent {rec.label}  ·  " if rec.label else ""
        road_txt = f"  ·  road {rec.road_name}" if rec.road_name else ""
        fig.text(0.01, 0.972, f"{who}{rec.scene.name} ({noise_txt}){road_txt}  ·  start heading {rec.heading_deg:+g}°  ·  "
                              f"noise seed {rec.noise_seed}  ·  {rec.settings.perception} perception  ·  "
                              f"{rec.summary['steps']} steps, fitness {rec.summary['fitness']:.2f}",
                 fontsize=12, va="center", weight="bold")

        # pixel panels: the axes give frame and title, the pixels are pasted per frame
        w = 0.35
        self.ax_cam = ax = fig.add_axes([0.01, 0.425, w, w * aspect * cam.height / cam.width])
        ax.set_title(f"camera {cam.width}×{cam.height} (reference renderer) at the pose sensed from", fontsize=9)
        w = 0.15
        self.ax_mix = ax = fig.add_axes([0.385, 0.62, w, w * aspect])
        ax.set_title("controller input αR+βG+γB\n(mixed 5×5 grid, grey 0..1)", fontsize=9)
        self.ax_raw = []
        w = 0.058
        for ch in range(3):
            ax = fig.add_axes([0.372 + ch * 0.064, 0.425, w, w * aspect])
            name = CHANNELS[ch][0].upper()
            ax.set_title(f"{name} (noise ch.)" if ch == noise else name, fontsize=9,
                         color=LEFT_ROAD_COLOUR if ch == noise else "black")
            self.ax_raw.append(ax)
        raw_note = ("raw fast-sensor R, G, B grids, before the noise\nchannel is replaced by U(0,1) noise" if noise >= 0
                    else "raw fast-sensor R, G, B grids\n(this scene has no noise channel)")
        fig.text(0.465, 0.405, raw_note, fontsize=8, ha="center", va="top", color="#444")
        self.ax_follow = ax = fig.add_axes([0.565, 0.425, 0.425, 0.505])
        ax.set_title("close-up, robot-centred (robot at the sensing pose); white bar: 1 m", fontsize=9)
        for ax in [self.ax_cam, self.ax_mix, *self.ax_raw, self.ax_follow]:
            ax.set_xticks([])
            ax.set_yticks([])

        radius = rec.settings.on_road_radius_m
        body_r = rec.settings.robot.body_radius_m
        handles = [
            Line2D([], [], color="white", lw=1, label=f"on-road circles (r {radius:.2f} m)"),
            Line2D([], [], color="#00c853", lw=2, label="start tile"),
            Line2D([], [], color=LEFT_ROAD_COLOUR, lw=2, label="penultimate tile"),
            Line2D([], [], color="#ffd600", lw=2, label="trail"),
            Line2D([], [], color="#ff6d00", lw=3, label="move in this step"),
            Patch(fc="#ffd600", alpha=0.4, label="camera view (to 2.5 m)"),
            Patch(fc="#ffd600", ec="black", label=f"robot body (r {body_r:.2f} m)"),
            Line2D([], [], color=LEFT_ROAD_COLOUR, marker="x", ls="none", ms=8, mew=2.5, label="left the road"),
        ]
        fig.legend(handles=handles, loc="lower left", bbox_to_anchor=(0.78, 0.005), ncol=2, fontsize=7,
                   facecolor="#c8c8c8", framealpha=1.0, edgecolor="none")

        # whole-road map: static but for the robot, its trail and the close-up's window
        self.ax_map = ax = fig.add_axes([0.515, 0.05, 0.26, 0.30])
        gp = self.ground
        stride = max(1, int(math.ceil(max(gp.rgb.shape[:2]) / 600)))
        ax.imshow(gp.rgb[::stride, ::stride], extent=gp.extent, interpolation="bilinear")
        for x, y in rec.road.centres:
            ax.add_patch(Circle((x, y), radius, fill=False, lw=0.3, ec="white", alpha=0.7))
        for k, colour in ((0, "#00c853"), (rec.road.n_tiles - 2, LEFT_ROAD_COLOUR)):
            o = _tile_outline(rec.road, k)
            ax.plot(o[:, 0], o[:, 1], color=colour, lw=1.0)
        ax.set_xlim(gp.extent[0], gp.extent[1])
        ax.set_ylim(gp.extent[2], gp.extent[3])
        ax.set_aspect("equal", adjustable="box")
        ax.tick_params(labelsize=7, pad=1)
        ax.set_title("whole road (m)", fontsize=9)
        (self.trail,) = [dyn(a) for a in ax.plot([], [], color="#ffd600", lw=1.2)]
        self.body = dyn(Circle((0, 0), body_r, fc="#ffd600", ec="black", lw=0.6))
        ax.add_patch(self.body)
        b = self.ax_follow.get_position()
        self.follow_half = (self.FOLLOW_HALF_WIDTH_M, self.FOLLOW_HALF_WIDTH_M * b.height * self.H / (b.width * self.W))
        self.window = dyn(Rectangle((0, 0), 2 * self.follow_half[0], 2 * self.follow_half[1], fill=False, ec="white", lw=0.8, ls="--"))
        ax.add_patch(self.window)

        # time series
        t = np.arange(n)
        leave = rec.leave_step
        self.ax_bar = ax = fig.add_axes([0.03, 0.07, 0.055, 0.26])
        self.bars = [dyn(b) for b in ax.bar([0, 1, 2], [0, 0, 0], color=CHANNEL_COLOURS, width=0.7)]
        ax.set_ylim(0, 1)
        ax.set_xticks([0, 1, 2], ["α", "β", "γ"], fontsize=10)
        ax.tick_params(axis="y", labelsize=8)
        ax.set_title("mix now", fontsize=9)

        self.ax_abg = ax = fig.add_axes([0.115, 0.07, 0.185, 0.26])
        self.abg_lines = []
        for ch, name in enumerate(("α", "β", "γ")):
            ax.plot(t, tr[:, COL["alpha"] + ch], color=CHANNEL_COLOURS[ch], lw=0.8, alpha=0.25)
            self.abg_lines.append(dyn(ax.plot([], [], color=CHANNEL_COLOURS[ch], lw=1.6, label=f"{name} ({CHANNELS[ch][0].upper()})")[0]))
        ax.set_ylim(0, 1)
        ax.legend(loc="upper right", fontsize=7, ncol=3, framealpha=0.8)
        ax.set_title("colour weights over the trial", fontsize=9)

        self.ax_wheel = ax = fig.add_axes([0.33, 0.07, 0.165, 0.26])
        s_max = rec.settings.robot.max_wheel_speed_mm_s
        self.wheel_lines = []
        for col, name, colour in (("s_left", "left", "#6a1b9a"), ("s_right", "right", "#00897b")):
            ax.plot(t, tr[:, COL[col]], color=colour, lw=0.8, alpha=0.25)
            self.wheel_lines.append(dyn(ax.plot([], [], color=colour, lw=1.6, label=name)[0]))
        ax.set_ylim(-1.05 * s_max, 1.05 * s_max)
        ax.axhline(0, color="#999", lw=0.5)
        ax.legend(loc="lower right", fontsize=7, ncol=2, framealpha=0.8)
        ax.set_title("wheel speeds (mm/s)", fontsize=9)

        self.cursors = []
        for ax in (self.ax_abg, self.ax_wheel):
            ax.set_xlim(-0.5, max(n - 0.5, 1))
            ax.set_xlabel("step (0.2 s)", fontsize=8, labelpad=1)
            ax.tick_params(labelsize=8)
            if leave is not None:
                ax.axvline(leave, color=LEFT_ROAD_COLOUR, lw=1.0, ls="--")
            self.cursors.append(dyn(ax.axvline(0, color="black", lw=0.8)))

        self.canvas.draw()
        self.static_rgb = np.asarray(self.canvas.buffer_rgba())[..., :3].copy()
        # only this band of the Matplotlib picture changes from frame to frame
        from matplotlib.transforms import Bbox

        band = Bbox.union([a.bbox for a in (self.ax_bar, self.ax_abg, self.ax_wheel, self.ax_map)]).padded(3)
        self.background = self.canvas.copy_from_bbox(band)
        self.band = (max(0, int(self.H - band.y1)), min(self.H, int(math.ceil(self.H - band.y0))),
                     max(0, int(band.x0)), min(self.W, int(math.ceil(band.x1))))
        self.box_text = (int(0.625 * self.H), int(0.885 * self.H), int(0.785 * self.W), self.W - 4)
        self.box_cam = self._pixel_box(self.ax_cam)
        self.box_mix = self._pixel_box(self.ax_mix)
        self.box_raw = [self._pixel_box(a) for a in self.ax_raw]
        self.box_follow = self._pixel_box(self.ax_follow)
        self._init_pixels()
        self.fov_local = _fov_points(cam)
        self.x0 = rec.road.centres[0]
        self.d_ref = math.hypot(*(rec.road.centres[-1] - rec.road.centres[0]))
        moves = np.diff(np.vstack([rec.sense_poses[:1, :2], tr[:, 1:3]]), axis=0)
        self.path_len = np.nancumsum(np.hypot(moves[:, 0], moves[:, 1]))
        on = tr[:, COL["on_road"]] > 0
        self.reached = np.maximum.accumulate(np.where(on, tr[:, COL["tile"]], 0)).astype(int)

    def _pixel_box(self, ax) -> tuple[int, int, int, int]:
        """(row0, row1, col0, col1) of an axes' inside, in frame pixels (row 0 at the top)."""
        b = ax.get_window_extent()
        return (int(round(self.H - b.y1)) + 1, int(round(self.H - b.y0)) - 1, int(round(b.x0)) + 1, int(round(b.x1)) - 1)

    def _init_pixels(self) -> None:
        from matplotlib import font_manager
        from PIL import ImageFont

        px = self.dpi / 72.0
        mono = font_manager.findfont(font_manager.FontProperties(family="DejaVu Sans Mono"))
        bold = font_manager.findfont(font_manager.FontProperties(family="DejaVu Sans", weight="bold"))
        self.font_info = ImageFont.truetype(mono, max(6, int(round(10 * px))))
        self.font_cell = ImageFont.truetype(mono, max(5, int(round(7 * px))))
        self.font_banner = ImageFont.truetype(bold, max(8, int(round(24 * px))))
        r0, r1, c0, c1 = self.box_cam
        cam = self.record.camera
        self.cam_rows = (np.arange(r1 - r0) * cam.height) // (r1 - r0)
        self.cam_cols = (np.arange(c1 - c0) * cam.width) // (c1 - c0)
        self.grid_idx = {}
        for box in [self.box_mix, *self.box_raw]:
            r0, r1, c0, c1 = box
            g = cam.grid
            self.grid_idx[box] = ((np.arange(r1 - r0) * g) // (r1 - r0), (np.arange(c1 - c0) * g) // (c1 - c0))
        r0, r1, c0, c1 = self.box_follow
        self.follow_mpp = 2 * self.follow_half[0] / (c1 - c0)
        self.ground_fill = np.median(self.ground.rgb.reshape(-1, 3)[:: max(1, self.ground.rgb.size // 30000)], axis=0).astype(np.uint8)

    def _paste_grid(self, frame: np.ndarray, box, cells: np.ndarray, colour) -> None:
        """A 5×5 grid of values in [0, 1], shaded from black to ``colour`` (RGB 0..1)."""
        g = self.record.camera.grid
        rows, cols = self.grid_idx[box]
        rgb = (np.clip(cells.reshape(g, g), 0, 1)[..., None] * np.asarray(colour) * 255.0 + 0.5).astype(np.uint8)
        r0, r1, c0, c1 = box
        frame[r0:r1, c0:c1] = rgb[rows][:, cols]

    def _closeup_ground(self, x: float, y: float) -> np.ndarray:
        """The ground around (x, y), nearest texel, the close-up panel's size."""
        r0, r1, c0, c1 = self.box_follow
        gp = self.ground
        mpp = self.follow_mpp
        hw = self.follow_half[0]
        hh = 0.5 * (r1 - r0) * mpp
        wx = x - hw + (np.arange(c1 - c0) + 0.5) * mpp
        wy = y + hh - (np.arange(r1 - r0) + 0.5) * mpp
        cols = np.floor((wx - gp.extent[0]) / gp.metres_per_px).astype(np.int64)
        rows = np.floor((gp.extent[3] - wy) / gp.metres_per_px).astype(np.int64)
        h, w = gp.rgb.shape[:2]
        ok_c = (cols >= 0) & (cols < w)
        ok_r = (rows >= 0) & (rows < h)
        panel = gp.rgb[np.clip(rows, 0, h - 1)][:, np.clip(cols, 0, w - 1)]
        panel[~ok_r] = self.ground_fill
        panel[:, ~ok_c] = self.ground_fill
        return panel

    def _closeup_overlay(self, d, t: int) -> None:
        """Circles, tiles, trail, camera view, robot and marks on the close-up panel (PIL, RGBA blending;
        the panel is its own image, so whatever lies outside it is clipped)."""
        rec = self.record
        row = rec.trace[t]
        x, y, hd = rec.sense_poses[t]
        r0, r1, c0, c1 = self.box_follow
        mpp = self.follow_mpp
        hw = self.follow_half[0]
        hh = 0.5 * (r1 - r0) * mpp

        def px(p):
            p = np.atleast_2d(p)
            return [((a - x + hw) / mpp, (y + hh - b) / mpp) for a, b in p]

        radius = rec.settings.on_road_radius_m / mpp
        near = np.flatnonzero((np.abs(rec.road.centres[:, 0] - x) < hw + 1.0) & (np.abs(rec.road.centres[:, 1] - y) < hh + 1.0))
        for k in near:
            (cx, cy), = px(rec.road.centres[k])
            d.ellipse([(cx - radius, cy - radius), (cx + radius, cy + radius)], outline=(255, 255, 255, 170), width=1)
        for k, colour in ((0, "#00c853"), (rec.road.n_tiles - 2, LEFT_ROAD_COLOUR)):
            if k in near:
                d.line(px(_tile_outline(rec.road, k)), fill=_rgb255(colour), width=2)
        c, s = math.cos(hd), math.sin(hd)
        rot = np.array([[c, s], [-s, c]])
        d.polygon(px(self.fov_local @ rot + (x, y)), fill=(255, 214, 0, 55), outline=(255, 214, 0, 160))
        trail = rec.sense_poses[: t + 1, :2]
        if len(trail) > 1:
            d.line(px(trail), fill=(255, 214, 0, 255), width=3, joint="curve")
        end = row[1:3]
        if np.all(np.isfinite(end)):
            d.line(px([[x, y], end]), fill=(255, 109, 0, 255), width=4)
        r = rec.settings.robot.body_radius_m / mpp
        (bx, by), = px([x, y])
        d.ellipse([(bx - r, by - r), (bx + r, by + r)], fill=(255, 214, 0, 215), outline=(0, 0, 0, 255), width=2)
        d.line([(bx, by), (bx + 1.5 * r * c, by - 1.5 * r * s)], fill=(0, 0, 0, 255), width=3)
        if row[COL["on_road"]] == 0 and np.all(np.isfinite(end)):
            (ex, ey), = px(end)
            m = 0.45 * r
            red = _rgb255(LEFT_ROAD_COLOUR) + (255,)
            d.line([(ex - m, ey - m), (ex + m, ey + m)], fill=red, width=5)
            d.line([(ex - m, ey + m), (ex + m, ey - m)], fill=red, width=5)
        bar = 1.0 / mpp
        d.line([(10, r1 - r0 - 12), (10 + bar, r1 - r0 - 12)], fill=(255, 255, 255, 255), width=4)

    def _update(self, t: int) -> None:
        """Matplotlib artists of step t."""
        rec = self.record
        tr = rec.trace
        row = tr[t]
        x, y, _ = rec.sense_poses[t]
        abg = row[COL["alpha"] : COL["alpha"] + 3]
        for b, v in zip(self.bars, abg):
            b.set_height(v if np.isfinite(v) else 0.0)
        ts = np.arange(t + 1)
        for ch, line in enumerate(self.abg_lines):
            line.set_data(ts, tr[: t + 1, COL["alpha"] + ch])
        for line, col in zip(self.wheel_lines, ("s_left", "s_right")):
            line.set_data(ts, tr[: t + 1, COL[col]])
        for c in self.cursors:
            c.set_xdata([t, t])
        trail = rec.sense_poses[: t + 1, :2]
        self.trail.set_data(trail[:, 0], trail[:, 1])
        self.body.set_center((x, y))
        self.window.set_xy((x - self.follow_half[0], y - self.follow_half[1]))

    def _pixels(self, frame: np.ndarray, t: int, image: np.ndarray) -> np.ndarray:
        """Pixel panels and text of step t over the Matplotlib frame (PIL only on small crops)."""
        from PIL import Image, ImageDraw

        rec = self.record
        row = rec.trace[t]
        n = rec.steps
        g = rec.camera.grid
        left = row[COL["on_road"]] == 0
        x, y, _ = rec.sense_poses[t]
        red = _rgb255(LEFT_ROAD_COLOUR)

        # camera image, upscaled (nearest), with the 5x5 grid over it
        r0, r1, c0, c1 = self.box_cam
        cam = image[self.cam_rows][:, self.cam_cols]
        for k in range(1, g):
            cx = (c1 - c0) * k // g
            ry = (r1 - r0) * k // g
            cam[:, cx] = cam[:, cx] // 3 + 170
            cam[ry, :] = cam[ry, :] // 3 + 170
        if left:
            im = Image.fromarray(cam)
            ImageDraw.Draw(im).text(((c1 - c0) // 2, (r1 - r0) // 2), "LEFT THE ROAD", font=self.font_banner, anchor="mm",
                                    fill=(255, 255, 255), stroke_width=max(2, self.dpi // 25), stroke_fill=red)
            cam = np.asarray(im)
        frame[r0:r1, c0:c1] = cam

        # the grids
        mixed = row[SENSOR0 : SENSOR0 + g * g]
        self._paste_grid(frame, self.box_mix, mixed, (1.0, 1.0, 1.0))
        m0, m1, n0, n1 = self.box_mix
        im = Image.fromarray(frame[m0:m1, n0:n1])
        d = ImageDraw.Draw(im)
        for k, v in enumerate(mixed):
            cy = (m1 - m0) * (k // g + 0.5) / g
            cx = (n1 - n0) * (k % g + 0.5) / g
            d.text((cx, cy), f"{v:.2f}", font=self.font_cell, anchor="mm", fill=(0, 0, 0) if v > 0.5 else (255, 255, 255))
        frame[m0:m1, n0:n1] = np.asarray(im)
        raw = rec.raw_grids[t]
        for ch, box in enumerate(self.box_raw):
            self._paste_grid(frame, box, raw[:, ch], tuple(v / 255.0 for v in _rgb255(CHANNEL_COLOURS[ch])))

        # the close-up
        panel = Image.fromarray(self._closeup_ground(x, y))
        self._closeup_overlay(ImageDraw.Draw(panel, "RGBA"), t)
        f0, f1, g0, g1 = self.box_follow
        frame[f0:f1, g0:g1] = np.asarray(panel)

        # the numbers
        ex, ey = row[1], row[2]
        d_a = math.hypot(ex - self.x0[0], ey - self.x0[1])
        sl, sr = row[COL["s_left"]], row[COL["s_right"]]
        abg = row[COL["alpha"] : COL["alpha"] + 3]
        status = "LEFT THE ROAD in this step" if left else ("on the road" + (" (trial over)" if t == n - 1 else ""))
        now = "-" if left or not np.isfinite(row[COL["tile"]]) else str(int(row[COL["tile"]]))
        lines = [
            f"step {t:4d} of {n}   t = {(t + 1) * rec.settings.robot.step_s:5.1f} s",
            f"D_a {d_a:6.2f} m     D_a/D_r {d_a / self.d_ref:5.3f}",
            f"path travelled {self.path_len[t]:6.2f} m",
            f"tiles reached {self.reached[t]:3d} of {rec.road.n_tiles} (on {now})",
            f"fitness so far {rec.fitness_so_far[t]:8.2f}",
            f"wheels L {sl:+6.1f}  R {sr:+6.1f} mm/s",
            f"α {abg[0]:.3f}  β {abg[1]:.3f}  γ {abg[2]:.3f}",
            status,
        ]
        q0, q1, p0, p1 = self.box_text
        im = Image.fromarray(frame[q0:q1, p0:p1])
        ImageDraw.Draw(im).multiline_text((0, 0), "\n".join(lines), font=self.font_info,
                                          spacing=int(0.45 * self.font_info.size), fill=red if left else (0, 0, 0))
        frame[q0:q1, p0:p1] = np.asarray(im)
        if left:  # red border
            b = max(3, self.dpi // 10)
            frame[:b] = red
            frame[-b:] = red
            frame[:, :b] = red
            frame[:, -b:] = red
        return frame

    def draw(self, t: int, image: np.ndarray) -> np.ndarray:
        """The frame of step ``t``; ``image`` is the camera image (h, w, 3) uint8 at its sensing pose."""
        self._update(t)
        self.canvas.restore_region(self.background)
        for a in self.dynamic:
            self.fig.draw_artist(a)
        r0, r1, c0, c1 = self.band
        frame = self.static_rgb.copy()
        frame[r0:r1, c0:c1] = np.asarray(self.canvas.buffer_rgba())[r0:r1, c0:c1, :3]
        return self._pixels(frame, t, image)

    @property
    def size(self) -> tuple[int, int]:
        """(width, height) of a frame in pixels."""
        return self.W, self.H



# --- writing ------------------------------------------------------------------------------------


def _format(path: Path) -> str:
    ext = path.suffix.lower()
    if ext == ".mp4":
        return "mp4"
    if ext == ".gif":
        return "gif"
    from roadevo.errors import UsageError

    raise UsageError(f"{path}: unknown video type {path.suffix!r}: expected .mp4 or .gif")


def _gif_frame(frame: np.ndarray):
    from PIL import Image

    return Image.fromarray(frame).quantize(colors=256, method=Image.Quantize.FASTOCTREE, dither=Image.Dither.NONE)


def write_video(record: TrialRecord, path: str | Path, every: int = 1, fps: float = 10.0, dpi: int | None = None,
                progress: bool = True, still: str | Path | None = None, still_step: int | None = None) -> dict:
    """Write the trial as .mp4 (H.264 via imageio-ffmpeg) or .gif (Pillow): one frame per
    shown step (:func:`frame_steps`). ``still`` also writes the frame of ``still_step`` as PNG.
    Returns {frames, width, height, seconds, steps}."""
    from tqdm import tqdm

    t0 = time.perf_counter()
    path = Path(path)
    fmt = _format(path)
    if not fps > 0 or every < 1:
        from roadevo.errors import UsageError

        raise UsageError(f"--fps must be > 0 and --every >= 1, got {fps} and {every}")
    steps = frame_steps(record.steps, every)
    if still is not None:
        s = record.steps // 2 if still_step is None else int(still_step)
        if not 0 <= s < record.steps:
            from roadevo.errors import UsageError

            raise UsageError(f"--still-step {s} is outside the trial's steps 0..{record.steps - 1}")
        if s not in steps:
            steps = np.unique(np.append(steps, s))
    images = camera_frames(record, steps)
    drawer = FrameDrawer(record, dpi or DEFAULT_DPI[fmt])
    width, height = drawer.size
    bar = tqdm(total=len(steps), unit="frame", desc=path.name, disable=not progress, dynamic_ncols=True, leave=False)
    video_steps = set(frame_steps(record.steps, every).tolist())
    n_written = 0
    if fmt == "mp4":
        try:
            import imageio.v2 as iio

            if importlib.util.find_spec("imageio_ffmpeg") is None:  # the plugin that writes mp4
                raise ImportError("imageio-ffmpeg")
        except ImportError:
            from roadevo.errors import OptionalDependencyError

            raise OptionalDependencyError("writing mp4 needs imageio and imageio-ffmpeg: pip install 'roadevo[video]' (or write a .gif)") from None

        writer = iio.get_writer(path, format="FFMPEG", mode="I", fps=fps, codec="libx264", quality=None,
                                pixelformat="yuv420p", macro_block_size=2, ffmpeg_log_level="error",
                                output_params=list(MP4_OUTPUT_PARAMS))
        gif_frames = None
    else:
        writer = None
        gif_frames = []
    try:
        for k, t in enumerate(steps):
            frame = drawer.draw(int(t), images[k])
            if still is not None and t == s:
                from PIL import Image

                Image.fromarray(frame).save(still)
            if int(t) in video_steps:
                if writer is not None:
                    writer.append_data(frame)
                else:
                    gif_frames.append(_gif_frame(frame))
                n_written += 1
            bar.update(1)
    finally:
        bar.close()
        if writer is not None:
            writer.close()
    if gif_frames is not None:
        gif_frames[0].save(path, save_all=True, append_images=gif_frames[1:], duration=1000.0 / fps, loop=0,
                           optimize=False, disposal=1)
    return {"frames": n_written, "width": width, "height": height, "steps": record.steps,
            "seconds": time.perf_counter() - t0}


def save_frame(record: TrialRecord, path: str | Path, step: int, dpi: int = DEFAULT_DPI["mp4"]) -> None:
    """One frame (the frame of ``step``) as an image file."""
    from PIL import Image

    images = camera_frames(record, np.array([step]))
    Image.fromarray(FrameDrawer(record, dpi).draw(int(step), images[0])).save(path)
