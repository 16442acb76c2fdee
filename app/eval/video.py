"""`tracklens eval-video VIDEO --labels CSV`: the ball run on a labelled video, scored per frame.

The video goes through `tracklens run` itself (``--source video:``, ``--no-rerun``,
``--tracks-out``), so the figures are those of the run a user makes. Labels are
``frame,u,v,radius_px,visible`` rows (`ballness_data.read_video_labels`). A labelled frame with
the ball visible is a hit when the run's detection lies within one labelled radius of its
centre; a detection on a frame whose label says the ball is not visible is false (counted apart
too where the detection is cut by the image border: the labels call a ball partly out of view
hidden, and the run still sees and measures it); a frame with the ball is tracked when the
run's state there is tracking or coasting. A hit is also counted as
sized when its radius is within a factor 2 of the label's: a fragment of the ball (its lit cap,
a strip between seams) lies within one radius of the centre too, but does not range the ball.

The figures above are the detector's (ODM found a blob). The tracker's are beside them: a
detection counts as measured only on a frame whose state is tracking, the track having taken
it as its measurement; a coasting track found a blob but did not use it (cut by the border, no
range, outside the gate). The labels are of the frames as the video holds them; with a camera
config of a camera mounted turned (`[camera] turn_deg`) they are turned upright as the run
turns its frames.
"""

from __future__ import annotations

import csv
import math
import tempfile
from dataclasses import asdict, dataclass
from pathlib import Path

from tracklens.app.config import load_world
from tracklens.app.eval.ballness_data import Circle, read_video_labels
from tracklens.app.sources.upright import upright_point
from tracklens.drivers.video import video_size

TRACKING_STATES = ("tracking", "coasting")


@dataclass(frozen=True)
class VideoScore:
    visible: int  # labelled frames with the ball
    hits: int  # ... with a detection within one radius of the label
    tracked: int  # ... with a track running (tracking or coasting)
    hidden: int  # labelled frames without the ball
    false: int  # ... with a detection
    unlabelled: int  # run frames with no label row
    sized: int = 0  # hits whose radius is within a factor 2 of the label's
    measured_hits: int = 0  # hits on frames whose track took the detection (state tracking)
    measured_false: int = 0  # false detections the track took
    false_clipped: int = 0  # false detections cut by the image border (the ball partly in view)

    @property
    def hit_rate(self) -> float:
        return self.hits / self.visible if self.visible else math.nan

    @property
    def false_rate(self) -> float:
        return self.false / self.hidden if self.hidden else math.nan

    @property
    def tracked_rate(self) -> float:
        return self.tracked / self.visible if self.visible else math.nan

    @property
    def measured_hit_rate(self) -> float:
        return self.measured_hits / self.visible if self.visible else math.nan

    @property
    def measured_false_rate(self) -> float:
        return self.measured_false / self.hidden if self.hidden else math.nan

    def summary(self) -> str:
        return (
            f"ball found within one radius on {self.hits}/{self.visible} labelled frames "
            f"({self.hit_rate:.1%}; {self.sized} of them the ball's size, its radius within a"
            f" factor 2); a track running on {self.tracked}/{self.visible} "
            f"({self.tracked_rate:.1%}); detections on {self.false}/{self.hidden} frames "
            f"without the ball ({self.false_rate:.1%}; {self.false_clipped} of them cut by the"
            f" image border). Taken by the track as its measurement:"
            f" hits {self.measured_hits}/{self.visible} ({self.measured_hit_rate:.1%}),"
            f" false {self.measured_false}/{self.hidden} ({self.measured_false_rate:.1%})"
        )

    def as_dict(self) -> dict:
        return {
            **asdict(self),
            "hit_rate": self.hit_rate,
            "false_rate": self.false_rate,
            "tracked_rate": self.tracked_rate,
            "measured_hit_rate": self.measured_hit_rate,
            "measured_false_rate": self.measured_false_rate,
        }


def score_tracks(labels: dict[int, Circle | None], tracks_csv: Path) -> VideoScore:
    """Score a `--tracks-out` CSV against video labels."""
    visible = hits = tracked = hidden = false = unlabelled = sized = measured_hits = 0
    measured_false = false_clipped = 0
    with tracks_csv.open(newline="") as f:
        for row in csv.DictReader(f):
            frame = int(row["frame"])
            if frame not in labels:
                unlabelled += 1
                continue
            ball = labels[frame]
            detected = row["detected"] == "1" and row["u"] != ""
            measured = detected and row["state"] == "tracking"
            if ball is None:
                hidden += 1
                false += int(detected)
                measured_false += int(measured)
                false_clipped += int(detected and row.get("clipped") == "1")
                continue
            visible += 1
            tracked += int(row["state"] in TRACKING_STATES)
            if detected:
                d = math.hypot(float(row["u"]) - ball.u, float(row["v"]) - ball.v)
                hits += int(d <= ball.r)
                measured_hits += int(measured and d <= ball.r)
                radius = row.get("radius_px") or ""
                sized += int(d <= ball.r and radius != "" and 0.5 <= float(radius) / ball.r <= 2.0)
    return VideoScore(
        visible,
        hits,
        tracked,
        hidden,
        false,
        unlabelled,
        sized,
        measured_hits,
        measured_false,
        false_clipped,
    )


def upright_labels(
    labels: dict[int, Circle | None], video: Path, turn_deg: int
) -> dict[int, Circle | None]:
    """`labels` of `video`'s frames as sent, where the run sees them: turned back upright
    (`[camera] turn_deg`, `upright_frames`)."""
    if not turn_deg:
        return labels
    size = video_size(video)
    if size is None:
        raise ValueError(f"{video}: not a readable video")
    return {
        frame: None if c is None else Circle(*upright_point(c.u, c.v, *size, turn_deg), c.r)
        for frame, c in labels.items()
    }


def eval_video(
    video: Path, labels: Path, camera_config: Path | None, config: Path | None
) -> tuple[VideoScore, Path]:
    """Run the ball pipeline on `video` through `tracklens run`; its score and the CSV kept."""
    from tracklens.app.cli import main as cli_main

    truth = read_video_labels(labels)
    if camera_config is not None:
        truth = upright_labels(truth, video, load_world(camera_config).turn_deg)
    out = Path(tempfile.mkdtemp(prefix="tracklens-eval-video-")) / "tracks.csv"
    args = ["run", "--source", f"video:{video}", "--no-rerun", "--tracks-out", str(out)]
    if camera_config is not None:
        args += ["--camera-config", str(camera_config)]
    if config is not None:
        args += ["--config", str(config)]
    code = cli_main(args)
    if code != 0 or not out.is_file():
        raise ValueError(f"{video}: the run failed (exit {code})")
    return score_tracks(truth, out), out
