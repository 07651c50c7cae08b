"""The eye: the pinhole camera, the reference renderer and the fast 5×5 sensor."""
