"""The colours every figure and video of the package draws with, in one place."""

from __future__ import annotations

CHANNEL_COLOURS = ("#e53935", "#43a047", "#1e88e5")
"""R, G, B channels and their weights α, β, γ."""
SCENE_COLOURS = {1: "#d81b60", 2: "#1e88e5", 3: "#fb8c00"}
"""The three colour scenes."""
LEFT_ROAD_COLOUR = "#ff1744"
"""Leaving the road, the penultimate tile and the noise channel."""
START_TILE_COLOUR = "#00c853"
TRAIL_COLOUR = "#ffd600"
"""The robot's trail, body and camera view."""
MOVE_COLOUR = "#ff6d00"
"""The move of the step shown."""
WHEEL_COLOURS = ("#6a1b9a", "#00897b")
"""Left and right wheel speeds."""


def rgb255(hex_colour: str) -> tuple[int, int, int]:
    """'#rrggbb' as an (r, g, b) tuple of 0..255 integers."""
    return tuple(int(hex_colour[i : i + 2], 16) for i in (1, 3, 5))
