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

Each labelled frame's verdict (`FrameVerdict`: hit, miss, false, or no ball) is kept as well, for
`frames.jsonl` and the contact sheet of misses (`video_views.py`); the figures are counted from
those verdicts.
"""

from __future__ import annotations

import csv
import itertools
import math
from collections import Counter
from collections.abc import Sequence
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


@dataclass(frozen=True)
class FrameVerdict:
    """One labelled frame of the run: its label, the run's detection, and what that counts as."""

    frame: int
    label: Circle | None  # None: the label says the ball is not in view
    detection: Circle | None  # the run's blob; its radius NaN where the row gives none
    state: str  # the track's (searching, tracking, coasting, lost)
    confidence: float | None  # the blob's P(ball), where the run scored it
    clipped: bool  # the detection cut by the image border
    colour: str = ""  # the hue interval in use ("29-48"), "" before the search found one

    @property
    def hit(self) -> bool:
        """The detection within one labelled radius of the label's centre."""
        if self.label is None or self.detection is None:
            return False
        d = math.hypot(self.detection.u - self.label.u, self.detection.v - self.label.v)
        return d <= self.label.r

    @property
    def sized(self) -> bool:
        """A hit whose radius is within a factor 2 of the label's."""
        if not self.hit:
            return False
        assert self.label is not None and self.detection is not None
        return 0.5 <= self.detection.r / self.label.r <= 2.0

    @property
    def measured(self) -> bool:
        """The track took the detection as its measurement (state tracking)."""
        return self.detection is not None and self.state == "tracking"

    @property
    def verdict(self) -> str:
        """hit, miss (the ball, and no detection on it), false (a detection, no ball), or no
        ball (none there, none detected): `eval-images`' words."""
        if self.label is None:
            return "false" if self.detection is not None else "no ball"
        return "hit" if self.hit else "miss"


def _number(text: str | None) -> float | None:
    return float(text) if text else None


def _colour(row: dict[str, str]) -> str:
    lo, hi = row.get("hue_lo", ""), row.get("hue_hi", "")
    return f"{lo}-{hi}" if lo and hi else ""


def frame_verdicts(
    labels: dict[int, Circle | None], tracks_csv: Path
) -> tuple[list[FrameVerdict], int]:
    """Each labelled frame's verdict from a `--tracks-out` CSV, in its order, and how many of
    its rows have no label."""
    verdicts: list[FrameVerdict] = []
    unlabelled = 0
    with tracks_csv.open(newline="") as f:
        for row in csv.DictReader(f):
            frame = int(row["frame"])
            if frame not in labels:
                unlabelled += 1
                continue
            detection = None
            if row["detected"] == "1" and row["u"] != "":
                radius = _number(row.get("radius_px"))
                r = math.nan if radius is None else radius
                detection = Circle(float(row["u"]), float(row["v"]), r)
            verdicts.append(
                FrameVerdict(
                    frame,
                    labels[frame],
                    detection,
                    row["state"],
                    _number(row.get("confidence")),
                    row.get("clipped") == "1",
                    _colour(row),
                )
            )
    return verdicts, unlabelled


def score_verdicts(verdicts: Sequence[FrameVerdict], unlabelled: int = 0) -> VideoScore:
    """The run's figures from its frames' verdicts."""
    shown = [v for v in verdicts if v.label is not None]
    hidden = [v for v in verdicts if v.label is None]
    false = [v for v in hidden if v.detection is not None]
    return VideoScore(
        visible=len(shown),
        hits=sum(v.hit for v in shown),
        tracked=sum(v.state in TRACKING_STATES for v in shown),
        hidden=len(hidden),
        false=len(false),
        unlabelled=unlabelled,
        sized=sum(v.sized for v in shown),
        measured_hits=sum(v.hit and v.measured for v in shown),
        measured_false=sum(v.measured for v in false),
        false_clipped=sum(v.clipped for v in false),
    )


def score_tracks(labels: dict[int, Circle | None], tracks_csv: Path) -> VideoScore:
    """Score a `--tracks-out` CSV against video labels."""
    return score_verdicts(*frame_verdicts(labels, tracks_csv))


def verdict_line(v: FrameVerdict) -> dict:
    """One JSON line of `frames.jsonl`."""

    def circle(c: Circle | None) -> list[float | None] | None:
        if c is None:
            return None
        return [round(c.u, 2), round(c.v, 2), round(c.r, 2) if math.isfinite(c.r) else None]

    return {
        "frame": v.frame,
        "verdict": v.verdict,
        "state": v.state,
        "label": circle(v.label),
        "detection": circle(v.detection),
        "confidence": None if v.confidence is None else round(v.confidence, 4),
        "clipped": v.clipped,
        "colour": v.colour,
    }


@dataclass(frozen=True)
class ColourSpan:
    """Consecutive labelled frames a run tracked in one colour, and what they counted as: when
    a run follows the hand, which search changed the colour, and when, is the first thing to
    read."""

    colour: str  # "" before the search found one
    first: int  # frame
    last: int
    hits: int
    misses: int
    false: int

    def describe(self) -> str:
        colour = self.colour or "none yet"
        return (
            f"{colour} on frames {self.first}-{self.last} ({self.hits} hits, {self.misses}"
            f" misses, {self.false} false)"
        )


def colour_spans(verdicts: Sequence[FrameVerdict]) -> list[ColourSpan]:
    """The run's colours in use, span by span, in frame order."""
    spans = []
    for colour, group in itertools.groupby(verdicts, key=lambda v: v.colour):
        frames = list(group)
        words = Counter(v.verdict for v in frames)
        first, last = frames[0].frame, frames[-1].frame
        spans.append(ColourSpan(colour, first, last, words["hit"], words["miss"], words["false"]))
    return spans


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


@dataclass(frozen=True)
class VideoRun:
    """A labelled video's run: its figures, each labelled frame's verdict, and its rows."""

    score: VideoScore
    verdicts: list[FrameVerdict]
    tracks: Path  # the run's `--tracks-out` CSV
    turn_deg: int  # the frames were turned back upright by this (`[camera] turn_deg`)


def eval_video(
    video: Path,
    labels: Path,
    camera_config: Path | None,
    config: Path | None,
    tracks: Path,
) -> VideoRun:
    """Run the ball pipeline on `video` through `tracklens run`, its rows written to `tracks`,
    and score it."""
    from tracklens.app.cli import main as cli_main

    truth = read_video_labels(labels)
    turn_deg = 0 if camera_config is None else load_world(camera_config).turn_deg
    truth = upright_labels(truth, video, turn_deg)
    args = ["run", "--source", f"video:{video}", "--no-rerun", "--tracks-out", str(tracks)]
    if camera_config is not None:
        args += ["--camera-config", str(camera_config)]
    if config is not None:
        args += ["--config", str(config)]
    code = cli_main(args)
    if code != 0 or not tracks.is_file():
        raise ValueError(f"{video}: the run failed (exit {code})")
    verdicts, unlabelled = frame_verdicts(truth, tracks)
    return VideoRun(score_verdicts(verdicts, unlabelled), verdicts, tracks, turn_deg)
