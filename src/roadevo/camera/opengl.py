"""The paper's own pipeline as a baseline: OpenGL draws the frame, NumPy reads it back and averages it.

The scene is the one the reference renderer (:mod:`roadevo.camera.render`) ray-casts: a
tiled ground plane, road tiles composited in order with 'over' blending, and the sky
panorama wherever the ground is farther than the camera's far distance. Here it is drawn
through ``moderngl`` on a headless EGL context (Mesa's llvmpipe on a machine without a
GPU), so it serves twice: as the speed baseline the fast sensor is measured against, and
as an independent check of the reference renderer.

``moderngl`` is an optional extra (``pip install roadevo[opengl]``): it is imported only
when a renderer is created, so importing this module never needs it.
"""

from __future__ import annotations

import math
from collections.abc import Iterator

import numpy as np

from roadevo.camera.camera import Camera, pixel_geometry
from roadevo.errors import OptionalDependencyError
from roadevo.scene.road import Road
from roadevo.scene.scenes import Scene

INSTALL_HINT = (
    "pip install roadevo[opengl]  (moderngl), and on Debian/Ubuntu: "
    "apt-get install libegl1 libegl-mesa0 libgl1 libgl1-mesa-dri  (headless EGL with Mesa)"
)
"""What to install for the OpenGL baseline; quoted by every error about it."""

_GLSL_VERSION = 330

# Option → (moderngl renderbuffer dtype, NumPy read-back dtype). moderngl's 'f1' is the
# normalised GL_RGBA8 (its 'u1' would be the integer format GL_RGBA8UI, which cannot blend).
_FRAMEBUFFERS = {"float32": ("f4", np.float32), "rgba8": ("f1", np.uint8)}

# The ground and the tiles share the far-distance test. OpenGL's own far plane clips by
# depth along the optical axis, but the reference shows sky where the *ray length* to the
# ground exceeds ``far_m``; so the projection's far plane is pushed out of the way and each
# fragment is discarded by its distance to the optical centre instead. Positions are kept
# relative to the camera so that float32 stays exact to micrometres wherever the robot is.
_TILE_VS = """
#version 330
uniform vec2 eye_xy;
uniform float eye_z;
uniform mat3 world_to_eye;
uniform mat4 projection;
in vec2 in_xy;
in vec2 in_st;
out vec3 v_rel;
out vec2 v_st;
void main() {
    v_rel = vec3(in_xy - eye_xy, -eye_z);
    v_st = in_st;
    gl_Position = projection * vec4(world_to_eye * v_rel, 1.0);
}
"""

# Road tiles and ground share their fragment shader but for the colour: a tile keeps its
# texture's alpha (the faded edge blends into the ground), the ground is opaque.
_DISTANCE_CLIPPED_FS = """
#version 330
uniform sampler2D tex;
uniform float far_m;
in vec3 v_rel;
in vec2 v_st;
out vec4 colour;
void main() {{
    if (length(v_rel) > far_m) discard;
    colour = {colour};
}}
"""

_TILE_FS = _DISTANCE_CLIPPED_FS.format(colour="texture(tex, v_st)")

# The ground quad follows the camera (it only has to reach past ``far_m``) and its texture
# coordinates come from the world position; the camera position is passed modulo the
# texture period so that large coordinates do not eat float32 precision.
_GROUND_VS = """
#version 330
uniform vec2 eye_xy_wrapped;
uniform float eye_z;
uniform float radius;
uniform float inv_size;
uniform mat3 world_to_eye;
uniform mat4 projection;
in vec2 in_corner;
out vec3 v_rel;
out vec2 v_st;
void main() {
    v_rel = vec3(in_corner * radius, -eye_z);
    v_st = (eye_xy_wrapped + v_rel.xy) * inv_size;
    gl_Position = projection * vec4(world_to_eye * v_rel, 1.0);
}
"""

_GROUND_FS = _DISTANCE_CLIPPED_FS.format(colour="vec4(texture(tex, v_st).rgb, 1.0)")

# The sky is a full-screen pass drawn first: every pixel gets the panorama in its ray's
# world direction, and the ground overwrites it where it is near enough. Computing the ray
# from gl_FragCoord with the pinhole model reproduces the reference's per-pixel direction
# exactly, which a textured sky-box would only approximate.
_SKY_VS = """
#version 330
in vec2 in_corner;
void main() { gl_Position = vec4(in_corner, 0.0, 1.0); }
"""

_SKY_FS = """
#version 330
uniform sampler2D tex;
uniform vec3 forward;
uniform vec3 right;
uniform vec3 up;
uniform vec2 centre_px;
uniform float height_px;
uniform float inv_focal;
uniform float min_el;
out vec4 colour;
const float PI = 3.14159265358979;
void main() {
    float xc = (gl_FragCoord.x - centre_px.x) * inv_focal;
    float yc = ((height_px - gl_FragCoord.y) - centre_px.y) * inv_focal;  // image rows grow downwards
    vec3 ray = forward + xc * right - yc * up;
    float az = atan(ray.y, ray.x);
    float el = atan(ray.z, length(ray.xy));
    vec2 st = vec2(az / (2.0 * PI), (el - min_el) / (0.5 * PI - min_el));
    colour = vec4(texture(tex, st).rgb, 1.0);
}
"""


def create_context():
    """A standalone moderngl context: headless EGL first, then the platform default (GLX with a
    display); :class:`OptionalDependencyError` naming what to install when neither starts."""
    try:
        import moderngl
    except ImportError as e:
        raise OptionalDependencyError(f"the OpenGL baseline needs moderngl, which is not installed ({e}); install: {INSTALL_HINT}") from None
    errors = []
    for kwargs in ({"backend": "egl"}, {}):
        try:
            return moderngl.create_standalone_context(require=_GLSL_VERSION, **kwargs)
        except Exception as e:  # moderngl/glcontext raise bare Exception or ValueError for missing libraries
            errors.append(f"{kwargs.get('backend', 'default')}: {e}")
    raise OptionalDependencyError(
        f"cannot create an OpenGL {_GLSL_VERSION // 100}.{_GLSL_VERSION // 10 % 10} context ({'; '.join(errors)}); install: {INSTALL_HINT}"
    )


def _rgba(a: np.ndarray) -> np.ndarray:
    """(h, w, 3|4) → contiguous float32 RGBA: four float components keep rows aligned and
    the texels exact (no 8-bit rounding, which would add ~0.002 of error)."""
    a = np.asarray(a, np.float32)
    if a.shape[2] == 3:
        a = np.dstack([a, np.ones(a.shape[:2], np.float32)])
    return np.ascontiguousarray(a)


def _tile_vertices(road: Road) -> np.ndarray:
    """Two triangles per tile, in the road's order: (world x, world y, s, t) per vertex.
    Order matters: OpenGL blends primitives of one draw call in submission order, which is
    what makes later tiles lie over earlier ones as in the reference."""
    half = 0.5 * road.tile_size
    corners = np.array([(-1, -1), (1, -1), (1, 1), (-1, -1), (1, 1), (-1, 1)], np.float64) * half
    c = np.cos(road.headings)[:, None]
    s = np.sin(road.headings)[:, None]
    u, v = corners[None, :, 0], corners[None, :, 1]
    x = road.centres[:, 0:1] + c * u - s * v
    y = road.centres[:, 1:2] + s * u + c * v
    st = np.broadcast_to(corners / road.tile_size + 0.5, (road.n_tiles, 6, 2))
    return np.concatenate([np.stack([x, y], axis=-1), st], axis=-1).astype(np.float32).reshape(-1, 4)


class OpenGLRenderer:
    """Draws camera frames of one scene and road with OpenGL; reads them back to NumPy.

    Poses are ``(n, 3)`` = (x, y, heading rad), as for :func:`roadevo.camera.render.render`.
    ``framebuffer`` is ``"float32"`` (agrees with the reference to texture filtering
    precision) or ``"rgba8"`` (what a default window framebuffer gives: 8 bits a channel,
    quantised to 1/255, and cheaper to blend and read back). The context is released by
    :meth:`close` or a ``with`` block.
    """

    def __init__(self, scene: Scene, road: Road, camera: Camera = Camera(), framebuffer: str = "float32"):
        camera.validate()
        if framebuffer not in _FRAMEBUFFERS:
            raise ValueError(f"framebuffer must be 'float32' or 'rgba8', got {framebuffer!r}")
        self.scene = scene
        self.road = road
        self.camera = camera
        self.framebuffer = framebuffer
        self.ctx = create_context()
        try:
            self._build()
        except Exception:
            self.ctx.release()
            raise

    # --- setup -----------------------------------------------------------------------------

    def _build(self) -> None:
        import moderngl

        ctx, cam = self.ctx, self.camera
        self.info = dict(ctx.info)

        def texture(rgba: np.ndarray, repeat_x: bool, repeat_y: bool):
            h, w = rgba.shape[:2]
            t = ctx.texture((w, h), 4, _rgba(rgba).tobytes(), dtype="f4")  # row 0 = t 0: no flip needed
            # LINEAR without mipmaps is exactly the reference's bilinear tap; REPEAT / CLAMP_TO_EDGE
            # match its wrap (ground, sky azimuth) and clamp (tiles, sky elevation).
            t.filter = (moderngl.LINEAR, moderngl.LINEAR)
            t.repeat_x, t.repeat_y = repeat_x, repeat_y
            return t

        self._ground_tex = texture(self.scene.ground.rgba, True, True)
        self._road_tex = texture(self.scene.road.rgba, False, False)
        self._sky_tex = texture(self.scene.sky.rgb, True, False)

        self._ground_prog = ctx.program(vertex_shader=_GROUND_VS, fragment_shader=_GROUND_FS)
        self._tile_prog = ctx.program(vertex_shader=_TILE_VS, fragment_shader=_TILE_FS)
        self._sky_prog = ctx.program(vertex_shader=_SKY_VS, fragment_shader=_SKY_FS)

        quad = np.array([(-1, -1), (1, -1), (1, 1), (-1, -1), (1, 1), (-1, 1)], np.float32)
        self._quad_vbo = ctx.buffer(quad.tobytes())
        self._tile_vbo = ctx.buffer(_tile_vertices(self.road).tobytes())
        self._ground_vao = ctx.vertex_array(self._ground_prog, [(self._quad_vbo, "2f", "in_corner")])
        self._sky_vao = ctx.vertex_array(self._sky_prog, [(self._quad_vbo, "2f", "in_corner")])
        self._tile_vao = ctx.vertex_array(self._tile_prog, [(self._tile_vbo, "2f 2f", "in_xy", "in_st")])

        size = (cam.width, cam.height)
        self._gl_dtype, read_dtype = _FRAMEBUFFERS[self.framebuffer]
        self._colour = ctx.renderbuffer(size, 4, dtype=self._gl_dtype)
        self._fbo = ctx.framebuffer(color_attachments=[self._colour])
        self._readback = np.empty((cam.height, cam.width, 3), read_dtype)

        f = cam.focal_px
        near = cam.near_m
        far_clip = 2.0 * cam.far_m  # out of the way: the distance test in the shaders does the clipping
        # Pinhole with the principal point at the image centre and fx = fy, so window pixel
        # (col + 0.5, row + 0.5) carries exactly the reference's ray through that pixel.
        proj = np.array([
            [2 * f / cam.width, 0, 0, 0],
            [0, 2 * f / cam.height, 0, 0],
            [0, 0, -(far_clip + near) / (far_clip - near), -2 * far_clip * near / (far_clip - near)],
            [0, 0, -1, 0],
        ])
        inv_size = 1.0 / self.scene.ground.size_m
        for prog in (self._ground_prog, self._tile_prog):
            prog["projection"].write(proj.T.astype("f4").tobytes())  # GLSL matrices are column-major
            prog["far_m"].value = cam.far_m
            prog["eye_z"].value = cam.mount_height_m
            prog["tex"].value = 0
        # Every ground point within far_m of the camera lies inside a square of half-side far_m.
        self._ground_prog["radius"].value = 1.05 * cam.far_m
        self._ground_prog["inv_size"].value = inv_size
        self._sky_prog["tex"].value = 0
        self._sky_prog["centre_px"].value = (cam.width / 2, cam.height / 2)
        self._sky_prog["height_px"].value = float(cam.height)
        self._sky_prog["inv_focal"].value = 1.0 / f
        self._sky_prog["min_el"].value = math.radians(self.scene.sky.min_elevation_deg)
        # Shading the whole screen with the sky costs as much as the ground, yet it is seen only
        # in the top rows. Those rows are fixed by the camera (pixel_geometry), so the sky pass is
        # scissored to them, with two rows of margin for float32 disagreeing at the far boundary.
        sky_rows = np.flatnonzero(pixel_geometry(cam).is_sky.any(axis=1))
        n_sky = 0 if sky_rows.size == 0 else min(cam.height, int(sky_rows.max()) + 3)
        self._sky_scissor = (0, cam.height - n_sky, cam.width, n_sky) if n_sky else None

    # --- one frame -------------------------------------------------------------------------

    def _draw(self, pose) -> None:
        """Draw one pose into the framebuffer (left on the GPU)."""
        import moderngl

        if self.ctx is None:
            raise RuntimeError("this OpenGLRenderer is closed; create a new one")

        cam = self.camera
        x0, y0, hd = float(pose[0]), float(pose[1]), float(pose[2])
        c, s = math.cos(hd), math.sin(hd)
        p = math.radians(cam.pitch_deg)
        # The camera's axes in the world: the robot frame's (forward, right, up) turned by the heading.
        forward = np.array([math.cos(p) * c, math.cos(p) * s, -math.sin(p)])
        right = np.array([s, -c, 0.0])
        up = np.array([math.sin(p) * c, math.sin(p) * s, math.cos(p)])
        world_to_eye = np.stack([right, up, -forward])  # rows: eye x, y, z (OpenGL looks down -z)
        ex = x0 + c * cam.forward_offset_m
        ey = y0 + s * cam.forward_offset_m
        size = self.scene.ground.size_m
        m = world_to_eye.T.astype("f4").tobytes()

        fbo, ctx = self._fbo, self.ctx
        fbo.use()
        ctx.disable(moderngl.BLEND | moderngl.DEPTH_TEST | moderngl.CULL_FACE)
        # Black first: a pixel the passes below ever missed would show up in the tests as an
        # error instead of silently keeping the previous frame's colour.
        fbo.scissor = None
        fbo.clear(0.0, 0.0, 0.0, 1.0)

        if self._sky_scissor is not None:
            self._sky_prog["forward"].value = tuple(forward)
            self._sky_prog["right"].value = tuple(right)
            self._sky_prog["up"].value = tuple(up)
            self._sky_tex.use(0)
            fbo.scissor = self._sky_scissor
            self._sky_vao.render(moderngl.TRIANGLES)
            fbo.scissor = None

        self._ground_prog["world_to_eye"].write(m)
        self._ground_prog["eye_xy_wrapped"].value = (ex % size, ey % size)
        self._ground_tex.use(0)
        self._ground_vao.render(moderngl.TRIANGLES)

        self._tile_prog["world_to_eye"].write(m)
        self._tile_prog["eye_xy"].value = (ex, ey)
        self._road_tex.use(0)
        ctx.enable(moderngl.BLEND)
        ctx.blend_func = moderngl.SRC_ALPHA, moderngl.ONE_MINUS_SRC_ALPHA
        self._tile_vao.render(moderngl.TRIANGLES)

    def _read(self) -> np.ndarray:
        """Read the framebuffer back (glReadPixels) into the reused buffer; bottom row first."""
        self._fbo.read_into(self._readback, components=3, alignment=1, dtype=self._gl_dtype)
        return self._readback

    # --- public ----------------------------------------------------------------------------

    def iter_frames(self, poses) -> Iterator[np.ndarray]:
        """Yield each pose's image (height, width, 3), row 0 at the top, as a view of one
        reused buffer (float32 in [0, 1], or uint8 in 0..255 for ``"rgba8"``): valid until the next frame.
        Drawing and read-back only, so it times what the paper's renderer cost."""
        for pose in _check_poses(poses):
            self._draw(pose)
            yield self._read()[::-1]

    def render(self, poses) -> np.ndarray:
        """Camera images (n, height, width, 3), float32 in [0, 1], like the reference renderer's."""
        poses = _check_poses(poses)
        cam = self.camera
        out = np.empty((poses.shape[0], cam.height, cam.width, 3), np.float32)
        for i, frame in enumerate(self.iter_frames(poses)):
            out[i] = frame
        if self.framebuffer == "rgba8":
            out *= np.float32(1 / 255)
        return out

    def grid(self, poses) -> np.ndarray:
        """Per-cell channel means (n, grid, grid, 3), float64, rows top to bottom: each frame is
        read back and averaged in NumPy before the next is drawn, as in the paper."""
        poses = _check_poses(poses)
        cam = self.camera
        g = cam.grid
        rows, cols = cam.height // g, cam.width // g
        out = np.empty((poses.shape[0], g, g, 3))
        for i, pose in enumerate(poses):
            self._draw(pose)
            frame = self._read()
            # Rows first over whole contiguous image rows, then columns: ten times faster than
            # mean(axis=(1, 3)), which strides through the image, so the baseline is not handicapped.
            # The read-back is bottom-up; flipping the 5×5 result is cheaper than the image.
            sums = frame.reshape(g, rows, cam.width * 3).sum(axis=1, dtype=np.float64)
            out[i] = sums.reshape(g, g, cols, 3).sum(axis=2)[::-1]
        out /= rows * cols * (255.0 if self.framebuffer == "rgba8" else 1.0)
        return out

    def close(self) -> None:
        """Release the OpenGL context and everything made in it."""
        if self.ctx is not None:
            self.ctx.release()
            self.ctx = None

    def __enter__(self) -> OpenGLRenderer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _check_poses(poses) -> np.ndarray:
    poses = np.ascontiguousarray(np.atleast_2d(poses), dtype=np.float64)
    if poses.ndim != 2 or poses.shape[1] != 3 or not np.all(np.isfinite(poses)):
        raise ValueError(f"poses must be finite (n, 3) = (x, y, heading), got shape {poses.shape}")
    return poses
