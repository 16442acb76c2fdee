"""How far a browser's web viewer keeps up with a live run (it prints figures; not a test).

    python -m bench.web_viewer [--seconds 60] [--video jpeg h264]

For each video mode: `tracklens run --serve --realtime` (the ball on the simulator, 30 fps),
and headless Chromium (software rendering, `bench/browser.py`) on the printed URL. Every 5 s it
reads the newest frame the viewer holds and prints it beside the run's (30 fps since the URL was
printed), the viewer's rate over the last interval and its lag. The run's own report, at the
end, says how many items its link to the served viewer dropped.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from bench.browser import frames_received, missing, served_run, viewer_page, viewer_state

FPS = 30.0


def measure(video: str, seconds: float) -> None:
    with tempfile.TemporaryDirectory(prefix="tracklens-web-") as tmp:
        frames = str(int((seconds + 30) * FPS))
        args = ("--realtime", "--frames", frames, "--video", video, "--save", "w.rrd")
        with served_run(Path(tmp), *args) as served, viewer_page(served.url) as page:
            last: tuple[float, int] | None = None
            rates = []
            while (now := time.monotonic()) - served.started < seconds:
                time.sleep(5.0)
                now = time.monotonic()
                state = viewer_state(page)
                got = None if state is None else frames_received(state)
                run_frame = int((now - served.started) * FPS)
                if got is None:
                    print(f"{video}: {now - served.started:5.1f} s: run ~{run_frame}, viewer: none")
                    continue
                rate = "" if last is None else f"{(got - last[1]) / (now - last[0]):5.1f}"
                if last is not None:
                    rates.append((got - last[1]) / (now - last[0]))
                last = (now, got)
                print(
                    f"{video}: {now - served.started:5.1f} s: run ~{run_frame:5d}, viewer {got:5d}"
                    f" ({rate or '  -  '} frames/s), lag {(run_frame - got) / FPS:5.1f} s",
                    flush=True,
                )
            if rates:
                tail = rates[len(rates) // 2 :]
                print(
                    f"{video}: the viewer took {sum(tail) / len(tail):.1f} frames/s of the run's"
                    f" {FPS:g} over the second half"
                )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=60.0)
    parser.add_argument("--video", nargs="+", default=["jpeg", "h264"])
    args = parser.parse_args()
    why_not = missing()
    if why_not:
        raise SystemExit(f"web_viewer: {why_not}")
    for video in args.video:
        measure(video, args.seconds)


if __name__ == "__main__":
    main()
