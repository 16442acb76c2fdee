"""The detectors on real recordings nobody on this team made (``../shared/data``, see its README).

- RoboCup MSL robot-camera images (robocup_ml/20230709/r5, Apache-2.0, Andre Pool): how often the
  ACD's chosen blob lies in the labelled ball box, paper-literal against default.
- ball2.mp4 (MIT, Florian Trautweiler): a green ball held in front of a white wall; ACD on a few
  frames, then ODM on every hand-labelled frame (tests/fixtures/ball2_labels.csv).

Skipped, with the reason, when the data folder is absent (a user's clone does not have it).
"""

from __future__ import annotations

import csv
import dataclasses
from pathlib import Path

import cv2
import numpy as np
import pytest
from tracklens.app.eval.images import ball_boxes, find_labelled_images, outcomes, summarise
from tracklens.app.eval.metrics import point_in_box
from tracklens.pipelines.ball.acd import AcdConfig, consensus, detect_colour
from tracklens.pipelines.ball.acd.ballness import default_scorer
from tracklens.pipelines.ball.odm import OdmConfig, detect_ball

pytestmark = pytest.mark.slow  # the detectors over the shared real recordings

ROBOCUP = "robocup_ml/20230709/r5"
BALL2 = "ball_videos/ball2.mp4"
LABELS = Path(__file__).resolve().parent / "fixtures" / "ball2_labels.csv"


@pytest.fixture(scope="module")
def robocup(shared_data):
    images = find_labelled_images(shared_data(ROBOCUP))
    assert len(images) == 75
    return images


def _score(images, config: AcdConfig) -> dict[str, int]:
    """The shared scoring (`app.eval.images`), with the even/odd split of the tuning."""
    results = outcomes(images, config)
    assert all(len(r.boxes) == 1 for r in results)  # every image has exactly one ball
    hits = wrong = none = any_hit = even = 0
    for k, r in enumerate(results):
        any_hit += any(point_in_box(c.centre, r.boxes[0]) for c in r.candidates)
        if r.chosen is None:
            none += 1
        elif point_in_box(r.chosen, r.boxes[0]):
            hits += 1
            even += k % 2 == 0
        else:
            wrong += 1
    assert summarise(results)["hits"] == hits
    return {
        "hits": hits,
        "wrong": wrong,
        "none": none,
        "any_candidate": any_hit,
        "even": even,
        "odd": hits - even,
    }


def test_robocup_default_beats_literal(robocup) -> None:
    """Measured here: literal 12/75 (63 wrong picks: 0.84 false detections an image), default
    49/75 (26 wrong: 0.35 an image; 28/38 on the even-indexed images its contrast cue was tuned
    on, 21/37 on the odd ones; 25/75 before that cue); every image has exactly one ball and
    both modes always pick something. The thresholds leave a margin under the measurement.
    (The default's candidates are only the blobs it had to score, see `pipelines.ball.acd`.)"""
    n = len(robocup)
    literal = _score(robocup, AcdConfig(mode="literal"))
    default = _score(robocup, AcdConfig(mode="rules"))
    for name, s in (("literal", literal), ("default", default)):
        print(
            f"\nrobocup r5 ACD {name}: chosen in the ball box {s['hits']}/{n}, "
            f"false detections {s['wrong']} ({s['wrong'] / n:.2f} an image), none {s['none']}, "
            f"some candidate in the box {s['any_candidate']}/{n}; "
            f"even-indexed {s['even']}/{(n + 1) // 2}, odd {s['odd']}/{n // 2}"
        )
    assert literal["hits"] <= 16  # the paper's rule is weak here (README: 7/75 at its settings)
    assert default["hits"] >= 44
    assert default["odd"] >= 17  # the images the contrast cue was not tuned on
    assert default["hits"] >= literal["hits"] + 30
    assert default["wrong"] <= 31


# Balls of radius 3-5 px far off on the carpet, on two days: the half-scale sweep blurs them
# into the field's green, and none of its blobs reaches the threshold.
FAR_BALLS = (
    "robocup_ml/20230709/r6/cam0_20230709_102647.jpg",
    "robocup_ml/20260502/r5/cam0_20260502_133604.jpg",
)


@pytest.mark.parametrize("relative", FAR_BALLS)
def test_a_far_ball_the_half_scale_sweep_misses_is_found_among_the_full_scale_small_blobs(
    shared_data, relative: str
) -> None:
    """Without the full-scale pass (`small_radius_px = 0`) the image says "no ball"; with it
    the choice is a small blob in the ball's box, at the network's ``small_threshold`` or more."""
    path = shared_data(relative)
    image = cv2.imread(str(path))
    height, width = image.shape[:2]
    (box,) = ball_boxes(path.with_suffix(".txt"), width, height)
    config = AcdConfig()
    assert detect_colour(image, dataclasses.replace(config, small_radius_px=0.0)).chosen is None
    found = detect_colour(image, config)
    assert found.chosen is not None and point_in_box(found.chosen.centre, box)
    assert found.chosen.radius <= config.small_radius_px
    shipped = default_scorer().meta.small_threshold
    assert shipped is not None and found.chosen.confidence >= shipped == found.threshold


def _labels() -> list[dict[str, str]]:
    lines = [ln for ln in LABELS.read_text().splitlines() if not ln.startswith("#")]
    return list(csv.DictReader(lines))


def _ball2_frames(video: Path, indices: set[int]) -> dict[int, np.ndarray]:
    cap = cv2.VideoCapture(str(video))
    frames, i = {}, 0
    try:
        while len(frames) < len(indices):
            ok, frame = cap.read()
            if not ok:
                break
            if i in indices:
                frames[i] = frame
            i += 1
    finally:
        cap.release()
    return frames


def test_ball2_labels_are_well_formed() -> None:
    rows = _labels()
    assert len(rows) >= 20
    visible = [r for r in rows if r["state"] == "visible"]
    assert len(visible) >= 20
    assert {r["state"] for r in rows} <= {"visible", "partial", "absent"}
    assert any(r["state"] == "absent" for r in rows)
    frames = [int(r["frame"]) for r in rows]
    assert frames == sorted(frames) and frames[-1] - frames[0] > 900  # spread over the video
    for r in visible:
        assert 0 <= float(r["u"]) < 640 and 0 <= float(r["v"]) < 480 and float(r["radius_px"]) > 5


ACD_FRAMES = (0, 60, 120, 180, 240)  # frame 0 has no ball: agreement over frames copes


def test_ball2_found_within_its_radius(shared_data) -> None:
    rows = _labels()
    frames = _ball2_frames(shared_data(BALL2), {int(r["frame"]) for r in rows} | set(ACD_FRAMES))
    assert len(frames) == len({int(r["frame"]) for r in rows} | set(ACD_FRAMES))
    background = ("white",)
    acd = AcdConfig(mode="rules", background=background)
    results = [detect_colour(frames[k], acd) for k in ACD_FRAMES]
    interval = consensus(results)
    print(f"\nball2 ACD per frame: {[str(r.interval) for r in results]} -> {interval}")
    assert interval is not None and interval.contains(45)  # the ball's hue: about 40-50

    odm = OdmConfig()
    found, errors, visible, absent_hits = 0, [], 0, 0
    for r in rows:
        det = detect_ball(frames[int(r["frame"])], interval, odm, background=background).detection
        if r["state"] == "absent":
            absent_hits += det is not None
            continue
        if r["state"] != "visible":
            continue
        visible += 1
        if det is None:
            errors.append(None)
            continue
        err = float(np.hypot(det.u - float(r["u"]), det.v - float(r["v"])))
        errors.append(round(err, 1))
        found += err <= float(r["radius_px"])
    print(
        f"ball2 ODM: within the labelled radius in {found}/{visible} visible frames; "
        f"errors px {errors}; detections on {absent_hits} ball-free frames"
    )
    assert found >= 0.9 * visible
