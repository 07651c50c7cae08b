"""The layout of a video frame: where each panel sits, and the Matplotlib parts drawn once.

A frame is one 16 × 9 in figure. The panels that show pixels (camera image, grids, the
robot-centred close-up) are empty axes here, giving frame and title; :mod:`roadevo.analysis.video_drawing`
fills them per frame. The rest (title, legends, the whole-road map, the full-trial traces) is
drawn once and kept as a background; only a few artists move (``FrameLayout.dynamic``).

Panel positions are figure fractions ``(left, bottom, width[, height])``; a panel given
without a height is as tall as its content's pixel aspect makes it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from roadevo.analysis.style import CHANNEL_COLOURS, LEFT_ROAD_COLOUR, MOVE_COLOUR, START_TILE_COLOUR, TRAIL_COLOUR, WHEEL_COLOURS
from roadevo.analysis.topdown import tile_outline, topdown_image
from roadevo.camera.camera import Camera, pixel_geometry
from roadevo.camera.colour_space import COMPONENT_NAMES
from roadevo.evaluation.trial_record import COL, TrialRecord
from roadevo.scene.road import Road
from roadevo.scene.scenes import CHANNELS, Scene

FIGSIZE_IN = (16.0, 9.0)
"""Frame size in inches; at the default 80 dpi a frame is 1280×720 pixels."""
DEFAULT_DPI = {"mp4": 80, "gif": 50}

TITLE_AT = (0.01, 0.972)
CAMERA_PANEL = (0.01, 0.425, 0.35)
MIX_PANEL = (0.385, 0.62, 0.15)
RAW_PANELS = (0.372, 0.425, 0.058)
RAW_PANEL_STEP = 0.064
"""The three raw-channel grids side by side, this far apart."""
RAW_NOTE_AT = (0.465, 0.405)
CLOSEUP_PANEL = (0.565, 0.425, 0.425, 0.505)
LEGEND_AT = (0.78, 0.005)
MAP_PANEL = (0.515, 0.05, 0.26, 0.30)
BAR_PANEL = (0.03, 0.07, 0.055, 0.26)
WEIGHTS_PANEL = (0.115, 0.07, 0.185, 0.26)
WHEELS_PANEL = (0.33, 0.07, 0.165, 0.26)
TEXT_BOX = (0.625, 0.885, 0.785)
"""The numbers: from this top to this bottom (fractions of the height, from the top), and from
this left edge (fraction of the width) to 4 pixels from the frame's right edge."""
CLOSEUP_HALF_WIDTH_M = 3.0
"""The close-up spans 2 × this many metres across, centred on the robot."""
FOV_REACH_M = 2.5
"""The camera view is outlined this far ahead."""
MAP_MAX_PX = 600
"""The whole-road map is drawn from at most this many pixels a side of the ground picture."""


@dataclass(frozen=True, eq=False)
class GroundPicture:
    """The road on its ground, north up (row 0 at ``extent[3]``), uint8 RGB."""

    rgb: np.ndarray
    extent: tuple[float, float, float, float]
    """(x_min, x_max, y_min, y_max) in metres."""
    metres_per_px: float


def ground_picture(scene: Scene, road: Road, margin_m: float = 1.5, metres_per_px: float = 0.02) -> GroundPicture:
    """The top-down picture of :mod:`roadevo.analysis.topdown` (read from the sensor's world map)."""
    span = float(np.max(road.centres.max(axis=0) - road.centres.min(axis=0))) + 2 * (margin_m + road.tile_size)
    img = topdown_image(scene, road, margin_m=margin_m, max_px=max(256, int(math.ceil(span / metres_per_px)) + 8))
    rgb = np.clip(np.asarray(img.rgb) * 255.0 + 0.5, 0, 255).astype(np.uint8)
    return GroundPicture(rgb, tuple(float(v) for v in img.extent), float(img.metres_per_px))


def fov_points(camera: Camera, reach_m: float = FOV_REACH_M) -> np.ndarray:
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


def _title(rec: TrialRecord) -> str:
    noise = rec.scene.noise_channel
    noise_txt = f"noise in {CHANNELS[noise][0].upper()}" if noise >= 0 else "no noise channel"
    who = f"agent {rec.label}  ·  " if rec.label else ""
    road_txt = f"  ·  road {rec.road_name}" if rec.road_name else ""
    return (f"{who}{rec.scene.name} ({noise_txt}){road_txt}  ·  start heading {rec.heading_deg:+g}°  ·  "
            f"noise seed {rec.noise_seed}  ·  {rec.settings.perception} perception  ·  "
            f"{rec.summary['steps']} steps, fitness {rec.summary['fitness']:.2f}")


class FrameLayout:
    """The figure of a whole video with its static parts drawn, the artists that move
    (``dynamic``), and the pixel boxes (row0, row1, col0, col1) of the panels drawn per frame."""

    def __init__(self, record: TrialRecord, dpi: int = DEFAULT_DPI["mp4"], ground: GroundPicture | None = None):
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        self.record = record
        self.dpi = dpi
        self.fig = Figure(figsize=FIGSIZE_IN, dpi=dpi, facecolor="white")
        self.canvas = FigureCanvasAgg(self.fig)
        self.W, self.H = (int(round(v * dpi)) for v in FIGSIZE_IN)
        self.ground = ground if ground is not None else ground_picture(record.scene, record.road)
        self.dynamic = []
        self.fig.text(*TITLE_AT, _title(record), fontsize=12, va="center", weight="bold")
        self._pixel_panels()
        self._legend()
        self._road_map()
        self._time_series()
        self._keep_background()

    def _dyn(self, artist):
        """Mark an artist as one that moves from frame to frame."""
        artist.set_animated(True)
        self.dynamic.append(artist)
        return artist

    def _square_axes(self, left: float, bottom: float, width: float):
        """Axes ``width`` wide, as tall in pixels as they are wide."""
        return self.fig.add_axes([left, bottom, width, width * (self.W / self.H)])

    def _pixel_panels(self) -> None:
        """Camera image, mixed grid, raw grids and close-up: empty axes with titles."""
        rec, fig = self.record, self.fig
        cam = rec.camera
        noise = rec.scene.noise_channel
        left, bottom, w = CAMERA_PANEL
        aspect = self.W / self.H
        self.ax_cam = ax = fig.add_axes([left, bottom, w, w * aspect * cam.height / cam.width])
        ax.set_title(f"camera {cam.width}×{cam.height} (reference renderer) at the pose sensed from", fontsize=9)
        self.ax_mix = ax = self._square_axes(*MIX_PANEL)
        ax.set_title("controller input αR+βG+γB\n(mixed 5×5 grid, grey 0..1)", fontsize=9)
        self.ax_raw = []
        left, bottom, w = RAW_PANELS
        for ch in range(3):
            ax = self._square_axes(left + ch * RAW_PANEL_STEP, bottom, w)
            name = CHANNELS[ch][0].upper()
            ax.set_title(f"{name} (noise ch.)" if ch == noise else name, fontsize=9, color=LEFT_ROAD_COLOUR if ch == noise else "black")
            self.ax_raw.append(ax)
        raw_note = ("raw fast-sensor R, G, B grids, before the noise\nchannel is replaced by U(0,1) noise" if noise >= 0
                    else "raw fast-sensor R, G, B grids\n(this scene has no noise channel)")
        fig.text(*RAW_NOTE_AT, raw_note, fontsize=8, ha="center", va="top", color="#444")
        self.ax_follow = ax = fig.add_axes(list(CLOSEUP_PANEL))
        ax.set_title("close-up, robot-centred (robot at the sensing pose); white bar: 1 m", fontsize=9)
        for ax in [self.ax_cam, self.ax_mix, *self.ax_raw, self.ax_follow]:
            ax.set_xticks([])
            ax.set_yticks([])

    def _legend(self) -> None:
        """What the close-up's marks mean."""
        from matplotlib.lines import Line2D
        from matplotlib.patches import Patch

        s = self.record.settings
        handles = [
            Line2D([], [], color="white", lw=1, label=f"on-road circles (r {s.on_road_radius_m:.2f} m)"),
            Line2D([], [], color=START_TILE_COLOUR, lw=2, label="start tile"),
            Line2D([], [], color=LEFT_ROAD_COLOUR, lw=2, label="penultimate tile"),
            Line2D([], [], color=TRAIL_COLOUR, lw=2, label="trail"),
            Line2D([], [], color=MOVE_COLOUR, lw=3, label="move in this step"),
            Patch(fc=TRAIL_COLOUR, alpha=0.4, label=f"camera view (to {FOV_REACH_M:g} m)"),
            Patch(fc=TRAIL_COLOUR, ec="black", label=f"robot body (r {s.robot.body_radius_m:.2f} m)"),
            Line2D([], [], color=LEFT_ROAD_COLOUR, marker="x", ls="none", ms=8, mew=2.5, label="left the road"),
        ]
        self.fig.legend(handles=handles, loc="lower left", bbox_to_anchor=LEGEND_AT, ncol=2, fontsize=7,
                        facecolor="#c8c8c8", framealpha=1.0, edgecolor="none")

    def _road_map(self) -> None:
        """The whole road with its circles and marked tiles; the robot, its trail and the close-up's window move."""
        from matplotlib.patches import Circle, Rectangle

        rec = self.record
        self.ax_map = ax = self.fig.add_axes(list(MAP_PANEL))
        gp = self.ground
        stride = max(1, int(math.ceil(max(gp.rgb.shape[:2]) / MAP_MAX_PX)))
        ax.imshow(gp.rgb[::stride, ::stride], extent=gp.extent, interpolation="bilinear")
        for x, y in rec.road.centres:
            ax.add_patch(Circle((x, y), rec.settings.on_road_radius_m, fill=False, lw=0.3, ec="white", alpha=0.7))
        for k, colour in ((0, START_TILE_COLOUR), (rec.road.penultimate_tile, LEFT_ROAD_COLOUR)):
            o = tile_outline(rec.road, k)
            ax.plot(o[:, 0], o[:, 1], color=colour, lw=1.0)
        ax.set_xlim(gp.extent[0], gp.extent[1])
        ax.set_ylim(gp.extent[2], gp.extent[3])
        ax.set_aspect("equal", adjustable="box")
        ax.tick_params(labelsize=7, pad=1)
        ax.set_title("whole road (m)", fontsize=9)
        (self.trail,) = [self._dyn(a) for a in ax.plot([], [], color=TRAIL_COLOUR, lw=1.2)]
        self.body = self._dyn(Circle((0, 0), rec.settings.robot.body_radius_m, fc=TRAIL_COLOUR, ec="black", lw=0.6))
        ax.add_patch(self.body)
        b = self.ax_follow.get_position()
        self.follow_half = (CLOSEUP_HALF_WIDTH_M, CLOSEUP_HALF_WIDTH_M * b.height * self.H / (b.width * self.W))
        self.window = self._dyn(Rectangle((0, 0), 2 * self.follow_half[0], 2 * self.follow_half[1], fill=False, ec="white", lw=0.8, ls="--"))
        ax.add_patch(self.window)

    def _time_series(self) -> None:
        """The mix now as bars; colour weights and wheel speeds over the trial (faint) and so far, with a cursor."""
        rec = self.record
        tr = rec.trace
        t = np.arange(rec.steps)
        self.ax_bar = ax = self.fig.add_axes(list(BAR_PANEL))
        self.bars = [self._dyn(b) for b in ax.bar([0, 1, 2], [0, 0, 0], color=CHANNEL_COLOURS, width=0.7)]
        ax.set_ylim(0, 1)
        ax.set_xticks([0, 1, 2], ["α", "β", "γ"], fontsize=10)
        ax.tick_params(axis="y", labelsize=8)
        ax.set_title("mix now", fontsize=9)

        self.ax_abg = ax = self.fig.add_axes(list(WEIGHTS_PANEL))
        self.abg_lines = []
        for ch, name in enumerate(("α", "β", "γ")):
            ax.plot(t, tr[:, COL["alpha"] + ch], color=CHANNEL_COLOURS[ch], lw=0.8, alpha=0.25)
            component = COMPONENT_NAMES[rec.settings.colour_space][ch]  # R, G, B unless the run mixes another space
            self.abg_lines.append(self._dyn(ax.plot([], [], color=CHANNEL_COLOURS[ch], lw=1.6, label=f"{name} ({component})")[0]))
        ax.set_ylim(0, 1)
        ax.legend(loc="upper right", fontsize=7, ncol=3, framealpha=0.8)
        ax.set_title("colour weights over the trial", fontsize=9)

        self.ax_wheel = ax = self.fig.add_axes(list(WHEELS_PANEL))
        s_max = rec.settings.robot.max_wheel_speed_mm_s
        self.wheel_lines = []
        for col, name, colour in (("s_left", "left", WHEEL_COLOURS[0]), ("s_right", "right", WHEEL_COLOURS[1])):
            ax.plot(t, tr[:, COL[col]], color=colour, lw=0.8, alpha=0.25)
            self.wheel_lines.append(self._dyn(ax.plot([], [], color=colour, lw=1.6, label=name)[0]))
        ax.set_ylim(-1.05 * s_max, 1.05 * s_max)
        ax.axhline(0, color="#999", lw=0.5)
        ax.legend(loc="lower right", fontsize=7, ncol=2, framealpha=0.8)
        ax.set_title("wheel speeds (mm/s)", fontsize=9)

        self.cursors = []
        leave = rec.leave_step
        for ax in (self.ax_abg, self.ax_wheel):
            ax.set_xlim(-0.5, max(rec.steps - 0.5, 1))
            ax.set_xlabel(f"step ({rec.settings.robot.step_s:g} s)", fontsize=8, labelpad=1)
            ax.tick_params(labelsize=8)
            if leave is not None:
                ax.axvline(leave, color=LEFT_ROAD_COLOUR, lw=1.0, ls="--")
            self.cursors.append(self._dyn(ax.axvline(0, color="black", lw=0.8)))

    def _pixel_box(self, ax) -> tuple[int, int, int, int]:
        """(row0, row1, col0, col1) of an axes' inside, in frame pixels (row 0 at the top)."""
        b = ax.get_window_extent()
        return (int(round(self.H - b.y1)) + 1, int(round(self.H - b.y0)) - 1, int(round(b.x0)) + 1, int(round(b.x1)) - 1)

    def _keep_background(self) -> None:
        """Draw the static figure once; keep it, and the background of the band where artists move."""
        from matplotlib.transforms import Bbox

        self.canvas.draw()
        self.static_rgb = np.asarray(self.canvas.buffer_rgba())[..., :3].copy()
        band = Bbox.union([a.bbox for a in (self.ax_bar, self.ax_abg, self.ax_wheel, self.ax_map)]).padded(3)
        self.background = self.canvas.copy_from_bbox(band)
        self.band = (max(0, int(self.H - band.y1)), min(self.H, int(math.ceil(self.H - band.y0))),
                     max(0, int(band.x0)), min(self.W, int(math.ceil(band.x1))))
        top, bottom, left = TEXT_BOX
        self.box_text = (int(top * self.H), int(bottom * self.H), int(left * self.W), self.W - 4)
        self.box_cam = self._pixel_box(self.ax_cam)
        self.box_mix = self._pixel_box(self.ax_mix)
        self.box_raw = [self._pixel_box(a) for a in self.ax_raw]
        self.box_follow = self._pixel_box(self.ax_follow)

    @property
    def size(self) -> tuple[int, int]:
        """(width, height) of a frame in pixels."""
        return self.W, self.H
