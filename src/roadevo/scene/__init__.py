"""The world: roads, textures, the sky and the colour scenes."""
