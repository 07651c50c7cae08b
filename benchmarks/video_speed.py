"""Seconds to write a 200-step trial video with ``roadevo video`` (issue budget: < 20 s).

Run: ``python benchmarks/video_speed.py`` — times the whole command (trial, camera frames,
composition, encoding) for the straight-driving test genome on a straight 20-tile road.
"""

from __future__ import annotations

import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np


def measure_video(steps: int = 200, repeats: int = 2) -> dict:
    from imageio_ffmpeg import count_frames_and_secs

    from benchmarks.engine_speed import cruising_genomes
    from roadevo.cli.main import main
    from roadevo.scene.road import save_road, straight_road

    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        np.save(d / "agent.npy", cruising_genomes(1)[0])
        save_road(straight_road(20), d / "road.json")
        best = float("inf")
        for _ in range(repeats):
            t = time.perf_counter()
            rc = main(["video", str(d / "agent.npy"), "--road", str(d / "road.json"), "--steps", str(steps), "--out", str(d / "v.mp4"), "--quiet"])
            best = min(best, time.perf_counter() - t)
            if rc != 0:
                raise RuntimeError(f"roadevo video exited with {rc}")
        frames = count_frames_and_secs(str(d / "v.mp4"))[0]
    return {"video_steps": steps, "video_frames": frames, "video_seconds": best}


if __name__ == "__main__":
    print(json.dumps(measure_video(int(sys.argv[1]) if len(sys.argv) > 1 else 200), indent=1))
