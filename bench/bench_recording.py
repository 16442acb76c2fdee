"""What a recording costs: viewer memory and disk of the default run, and frames kept.

    .venv/bin/python -m bench.bench_recording [--frames N] [--source SRC] [--video jpeg|h264]

Runs `tracklens run` (the default: sim:exp1, 450 frames) to a temporary .rrd and prints:
- the data the viewer holds (the chunks' uncompressed Arrow bytes, what `rerun rrd stats` calls
  "data only, uncompressed", and what the viewer's memory panel showed), in total and for the
  largest entities;
- the file's size on disk, in total and per frame;
- the camera frames the .rrd holds against the frames the run processed (a replay keeps all).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from collections import Counter
from pathlib import Path

from rerun.chunk import RrdReader

from tests.rrd import Recording

MIB = 1024.0 * 1024.0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, help="stop after N frames (default: all)")
    parser.add_argument("--source", default="sim", help="the run's --source (default sim)")
    parser.add_argument("--video", default="jpeg", choices=["jpeg", "h264", "raw"])
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="tracklens-bench-") as tmp:
        rrd = Path(tmp) / "run.rrd"
        cmd = [sys.executable, "-m", "tracklens.app.cli", "run", "--source", args.source]
        cmd += ["--video", args.video, "--save", str(rrd)]
        if args.frames:
            cmd += ["--frames", str(args.frames)]
        done = subprocess.run(cmd, capture_output=True, text=True, timeout=1200)
        if done.returncode != 0:
            raise SystemExit(done.stderr[-1000:])
        line = next(x for x in done.stdout.splitlines() if " frames from " in x)
        frames = int(line.split(" frames from ")[0].split()[-1])
        per_entity: Counter[str] = Counter()
        for chunk in RrdReader(rrd).stream().collect().stream():
            per_entity[chunk.entity_path] += chunk.to_record_batch().nbytes
        image = "EncodedImage:blob" if args.video == "jpeg" else None
        kept = (
            len(Recording(rrd).frames_with("ball/camera/image", image))
            if image and args.source == "sim"
            else None
        )
        size = rrd.stat().st_size
    total = sum(per_entity.values())
    print(f"run: {' '.join(cmd[3:])}")
    print(f"frames processed: {frames}" + (f"; camera frames in the .rrd: {kept}" if kept else ""))
    print(f"viewer data (uncompressed chunks): {total / MIB:.1f} MiB")
    for entity, n in per_entity.most_common(5):
        print(f"  {entity}: {n / MIB:.2f} MiB ({n / max(frames, 1) / 1024:.1f} KiB a frame)")
    print(f"on disk: {size / MIB:.1f} MiB, {size / max(frames, 1) / 1024:.1f} KiB a frame")


if __name__ == "__main__":
    main()
