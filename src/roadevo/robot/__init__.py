"""The body: a Pioneer 3-AT modelled as a differential drive."""
