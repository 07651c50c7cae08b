"""Drawing a video frame on the layout of :mod:`roadevo.analysis.video_layout`.

Per frame the Matplotlib background is restored and only the artists that move are redrawn
(blitting); the pixel panels (camera image, grids, the robot-centred close-up) are then
filled with NumPy and the numbers and close-up overlays drawn with PIL, several times faster
than Matplotlib text and image resampling.
"""

from __future__ import annotations

import math

import numpy as np

from roadevo.analysis.style import CHANNEL_COLOURS, LEFT_ROAD_COLOUR, MOVE_COLOUR, START_TILE_COLOUR, TRAIL_COLOUR, rgb255
from roadevo.analysis.topdown import tile_outline
from roadevo.analysis.video_layout import DEFAULT_DPI, FrameLayout, GroundPicture, fov_points
from roadevo.evaluation.trial_record import COL

SENSOR0 = COL["sensor_0"]
RED = rgb255(LEFT_ROAD_COLOUR)
TRAIL = rgb255(TRAIL_COLOUR)


class FrameDrawer(FrameLayout):
    """One figure for a whole video (:class:`FrameLayout`) and the per-frame drawing on it.
    ``draw(t, image)`` returns the frame (H, W, 3) uint8."""

    def __init__(self, record, dpi: int = DEFAULT_DPI["mp4"], ground: GroundPicture | None = None):
        super().__init__(record, dpi, ground)
        self._load_fonts()
        self._index_pixels()
        rec = self.record
        tr = rec.trace
        self.fov_local = fov_points(rec.camera)
        self.x0 = rec.road.centres[0]
        self.d_ref = math.hypot(*(rec.road.centres[-1] - rec.road.centres[0]))
        moves = np.diff(np.vstack([rec.sense_poses[:1, :2], tr[:, COL["x"] : COL["y"] + 1]]), axis=0)
        self.path_len = np.nancumsum(np.hypot(moves[:, 0], moves[:, 1]))
        on = tr[:, COL["on_road"]] > 0
        self.reached = np.maximum.accumulate(np.where(on, tr[:, COL["tile"]], 0)).astype(int)

    def _load_fonts(self) -> None:
        from matplotlib import font_manager
        from PIL import ImageFont

        px = self.dpi / 72.0
        mono = font_manager.findfont(font_manager.FontProperties(family="DejaVu Sans Mono"))
        bold = font_manager.findfont(font_manager.FontProperties(family="DejaVu Sans", weight="bold"))
        self.font_info = ImageFont.truetype(mono, max(6, int(round(10 * px))))
        self.font_cell = ImageFont.truetype(mono, max(5, int(round(7 * px))))
        self.font_banner = ImageFont.truetype(bold, max(8, int(round(24 * px))))

    def _index_pixels(self) -> None:
        """Nearest-neighbour indices that upscale the camera image and the grids into their boxes."""
        r0, r1, c0, c1 = self.box_cam
        cam = self.record.camera
        self.cam_rows = (np.arange(r1 - r0) * cam.height) // (r1 - r0)
        self.cam_cols = (np.arange(c1 - c0) * cam.width) // (c1 - c0)
        g = cam.grid
        self.grid_idx = {}
        for box in [self.box_mix, *self.box_raw]:
            r0, r1, c0, c1 = box
            self.grid_idx[box] = ((np.arange(r1 - r0) * g) // (r1 - r0), (np.arange(c1 - c0) * g) // (c1 - c0))
        r0, r1, c0, c1 = self.box_follow
        self.follow_mpp = 2 * self.follow_half[0] / (c1 - c0)
        self.ground_fill = np.median(self.ground.rgb.reshape(-1, 3)[:: max(1, self.ground.rgb.size // 30000)], axis=0).astype(np.uint8)

    # --- Matplotlib -------------------------------------------------------------------------

    def _update(self, t: int) -> None:
        """Matplotlib artists of step t."""
        rec = self.record
        tr = rec.trace
        x, y, _ = rec.sense_poses[t]
        abg = tr[t, COL["alpha"] : COL["alpha"] + 3]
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

    # --- pixel panels -----------------------------------------------------------------------

    def _paste_grid(self, frame: np.ndarray, box, cells: np.ndarray, colour) -> None:
        """A 5×5 grid of values in [0, 1], shaded from black to ``colour`` (RGB 0..1)."""
        g = self.record.camera.grid
        rows, cols = self.grid_idx[box]
        rgb = (np.clip(cells.reshape(g, g), 0, 1)[..., None] * np.asarray(colour) * 255.0 + 0.5).astype(np.uint8)
        r0, r1, c0, c1 = box
        frame[r0:r1, c0:c1] = rgb[rows][:, cols]

    def _camera_panel(self, frame: np.ndarray, image: np.ndarray, left: bool) -> None:
        """The camera image, upscaled (nearest), with the grid over it and, if the robot left the road, a banner."""
        from PIL import Image, ImageDraw

        g = self.record.camera.grid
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
                                    fill=(255, 255, 255), stroke_width=max(2, self.dpi // 25), stroke_fill=RED)
            cam = np.asarray(im)
        frame[r0:r1, c0:c1] = cam

    def _grid_panels(self, frame: np.ndarray, t: int) -> None:
        """The mixed grid the controller saw, with its values, and the raw R, G, B grids."""
        from PIL import Image, ImageDraw

        rec = self.record
        g = rec.camera.grid
        mixed = rec.trace[t, SENSOR0 : SENSOR0 + g * g]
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
            self._paste_grid(frame, box, raw[:, ch], tuple(v / 255.0 for v in rgb255(CHANNEL_COLOURS[ch])))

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
        x, y, hd = rec.sense_poses[t]
        r0, r1, _, _ = self.box_follow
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
        for k, colour in ((0, START_TILE_COLOUR), (rec.road.penultimate_tile, LEFT_ROAD_COLOUR)):
            if k in near:
                d.line(px(tile_outline(rec.road, k)), fill=rgb255(colour), width=2)
        c, s = math.cos(hd), math.sin(hd)
        rot = np.array([[c, s], [-s, c]])
        d.polygon(px(self.fov_local @ rot + (x, y)), fill=TRAIL + (55,), outline=TRAIL + (160,))
        trail = rec.sense_poses[: t + 1, :2]
        if len(trail) > 1:
            d.line(px(trail), fill=TRAIL + (255,), width=3, joint="curve")
        end = rec.trace[t, COL["x"] : COL["y"] + 1]
        if np.all(np.isfinite(end)):
            d.line(px([[x, y], end]), fill=rgb255(MOVE_COLOUR) + (255,), width=4)
        r = rec.settings.robot.body_radius_m / mpp
        (bx, by), = px([x, y])
        d.ellipse([(bx - r, by - r), (bx + r, by + r)], fill=TRAIL + (215,), outline=(0, 0, 0, 255), width=2)
        d.line([(bx, by), (bx + 1.5 * r * c, by - 1.5 * r * s)], fill=(0, 0, 0, 255), width=3)
        if rec.trace[t, COL["on_road"]] == 0 and np.all(np.isfinite(end)):
            (ex, ey), = px(end)
            m = 0.45 * r
            d.line([(ex - m, ey - m), (ex + m, ey + m)], fill=RED + (255,), width=5)
            d.line([(ex - m, ey + m), (ex + m, ey - m)], fill=RED + (255,), width=5)
        bar = 1.0 / mpp
        d.line([(10, r1 - r0 - 12), (10 + bar, r1 - r0 - 12)], fill=(255, 255, 255, 255), width=4)

    def _closeup_panel(self, frame: np.ndarray, t: int) -> None:
        from PIL import Image, ImageDraw

        x, y, _ = self.record.sense_poses[t]
        panel = Image.fromarray(self._closeup_ground(x, y))
        self._closeup_overlay(ImageDraw.Draw(panel, "RGBA"), t)
        f0, f1, g0, g1 = self.box_follow
        frame[f0:f1, g0:g1] = np.asarray(panel)

    def _numbers(self, t: int, left: bool) -> list[str]:
        """The text lines of step t: time, distances, tiles, fitness so far, wheels, mix, status."""
        rec = self.record
        row = rec.trace[t]
        n = rec.steps
        d_a = math.hypot(row[COL["x"]] - self.x0[0], row[COL["y"]] - self.x0[1])
        sl, sr = row[COL["s_left"]], row[COL["s_right"]]
        abg = row[COL["alpha"] : COL["alpha"] + 3]
        status = "LEFT THE ROAD in this step" if left else ("on the road" + (" (trial over)" if t == n - 1 else ""))
        now = "-" if left or not np.isfinite(row[COL["tile"]]) else str(int(row[COL["tile"]]))
        return [
            f"step {t:4d} of {n}   t = {(t + 1) * rec.settings.robot.step_s:5.1f} s",
            f"D_a {d_a:6.2f} m     D_a/D_r {d_a / self.d_ref:5.3f}",
            f"path travelled {self.path_len[t]:6.2f} m",
            f"tiles reached {self.reached[t]:3d} of {rec.road.n_tiles} (on {now})",
            f"fitness so far {rec.fitness_so_far[t]:8.2f}",
            f"wheels L {sl:+6.1f}  R {sr:+6.1f} mm/s",
            f"α {abg[0]:.3f}  β {abg[1]:.3f}  γ {abg[2]:.3f}"
            + ("   REVERSED" if row[COL["reversed"]] == 1.0 else ""),  # always 0 without the reversal neuron
            status,
        ]

    def _text_panel(self, frame: np.ndarray, t: int, left: bool) -> None:
        from PIL import Image, ImageDraw

        q0, q1, p0, p1 = self.box_text
        im = Image.fromarray(frame[q0:q1, p0:p1])
        ImageDraw.Draw(im).multiline_text((0, 0), "\n".join(self._numbers(t, left)), font=self.font_info,
                                          spacing=int(0.45 * self.font_info.size), fill=RED if left else (0, 0, 0))
        frame[q0:q1, p0:p1] = np.asarray(im)

    def _red_border(self, frame: np.ndarray) -> None:
        b = max(3, self.dpi // 10)
        frame[:b] = RED
        frame[-b:] = RED
        frame[:, :b] = RED
        frame[:, -b:] = RED

    def _pixels(self, frame: np.ndarray, t: int, image: np.ndarray) -> np.ndarray:
        """Pixel panels and text of step t over the Matplotlib frame (PIL only on small crops)."""
        left = self.record.trace[t, COL["on_road"]] == 0
        self._camera_panel(frame, image, left)
        self._grid_panels(frame, t)
        self._closeup_panel(frame, t)
        self._text_panel(frame, t, left)
        if left:
            self._red_border(frame)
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
