"""`tracklens eval-video`: a run's tracks scored against per-frame labels (hit within one radius,
false detections on frames without the ball, frames with a track running)."""

from __future__ import annotations

import csv
import itertools
import json
from pathlib import Path

import cv2
import numpy as np
import pytest
from tracklens.app.cli import main
from tracklens.app.eval.ballness_data import Circle, read_video_labels
from tracklens.app.eval.image_views import TILE
from tracklens.app.eval.video import (
    ColourSpan,
    colour_spans,
    frame_verdicts,
    score_tracks,
    score_verdicts,
    verdict_line,
)

DATA = Path(__file__).resolve().parents[2] / "shared" / "data" / "ball_videos"
REPO = Path(__file__).resolve().parents[1]


def _tracks(path: Path, rows: list[tuple[int, str, str, str, str]]) -> Path:
    with path.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["frame", "detected", "u", "v", "state"])
        w.writerows(rows)
    return path


def test_hits_false_detections_and_tracked_frames(tmp_path) -> None:
    labels = {
        0: Circle(100, 100, 10),
        1: Circle(100, 100, 10),
        2: None,
        3: None,
        4: Circle(50, 50, 5),
    }
    tracks = _tracks(
        tmp_path / "t.csv",
        [
            (0, "1", "105", "105", "tracking"),  # 7.1 px from the label: a hit
            (1, "1", "115", "100", "coasting"),  # 15 px: not a hit, but tracked
            (2, "1", "10", "10", "tracking"),  # no ball there: false
            (3, "0", "", "", "searching"),
            (4, "0", "", "", "searching"),  # missed
            (9, "1", "1", "1", "tracking"),  # no label row
        ],
    )
    s = score_tracks(labels, tracks)
    assert (s.visible, s.hits, s.tracked, s.hidden, s.false, s.unlabelled) == (3, 1, 2, 2, 1, 1)
    assert s.hit_rate == pytest.approx(1 / 3) and s.false_rate == pytest.approx(0.5)
    assert "1/3 labelled frames" in s.summary()
    assert (s.measured_hits, s.measured_false) == (1, 1)


def test_a_blob_the_coasting_track_did_not_take_is_not_measured(tmp_path) -> None:
    labels = {0: Circle(100, 100, 10), 1: None, 2: None}
    tracks = _tracks(
        tmp_path / "t.csv",
        [
            (0, "1", "101", "100", "coasting"),  # found, not taken: a hit, not a measured one
            (1, "1", "100", "100", "coasting"),  # the ball held in the hand, not taken
            (2, "1", "100", "100", "tracking"),  # ... taken
        ],
    )
    s = score_tracks(labels, tracks)
    assert (s.hits, s.false) == (1, 2)
    assert (s.measured_hits, s.measured_false) == (0, 1)
    assert "hits 0/1 (0.0%), false 1/2 (50.0%)" in s.summary()


def test_false_detections_cut_by_the_border_are_counted_apart(tmp_path) -> None:
    labels = {0: None, 1: None, 2: None}
    path = tmp_path / "t.csv"
    with path.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["frame", "detected", "u", "v", "state", "clipped"])
        w.writerows(
            [
                (0, "1", "3", "100", "tracking", "1"),  # the ball half out of view
                (1, "1", "300", "200", "tracking", "0"),  # a whole blob where there is none
                (2, "0", "", "", "coasting", ""),
            ]
        )
    s = score_tracks(labels, path)
    assert (s.false, s.false_clipped) == (2, 1)
    assert "(66.7%; 1 of them cut by the image border)" in s.summary()


def test_a_fragment_near_the_centre_is_a_hit_but_not_the_ball_s_size(tmp_path) -> None:
    labels = {0: Circle(100, 100, 20), 1: Circle(100, 100, 20), 2: Circle(100, 100, 20)}
    tracks = tmp_path / "t.csv"
    with tracks.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["frame", "detected", "u", "v", "radius_px", "state"])
        w.writerows(
            [
                (0, "1", "104", "98", "21.0", "tracking"),  # the ball
                (1, "1", "106", "92", "3.0", "coasting"),  # its lit cap: a hit, not its size
                (2, "1", "100", "100", "45.0", "tracking"),  # the hand around it: too large
            ]
        )
    s = score_tracks(labels, tracks)
    assert (s.hits, s.sized) == (3, 1)
    assert "1 of them the ball's size" in s.summary()


def test_labels_with_a_bad_row_name_the_line(tmp_path) -> None:
    bad = tmp_path / "l.csv"
    bad.write_text("frame,u,v,radius_px,visible\n0,1,2,3,1\nx,1,2,3,1\n")
    with pytest.raises(ValueError, match=r"l\.csv:3"):
        read_video_labels(bad)


def test_visible_as_tools_write_it_is_read_and_anything_else_refused(tmp_path) -> None:
    labels = tmp_path / "l.csv"
    body = "frame,u,v,radius_px,visible\n0,,,,0.0\n1,10,20,5,1.0\n2,10,20,5,True\n"
    labels.write_text("\ufeff" + body, encoding="utf-8")  # a spreadsheet's byte-order mark
    assert read_video_labels(labels) == {0: None, 1: Circle(10, 20, 5), 2: Circle(10, 20, 5)}
    for row, problem in [
        ("0,10,20,5,2", r"l\.csv:2: visible is '2'"),
        ("0,10,20,5,", r"l\.csv:2: visible is ''"),
        ("0,,20,5,1", r"l\.csv:2: expected frame,u,v,radius_px as numbers"),
        ("0,10,20,0,1", r"l\.csv:2: a visible ball needs"),
        ("0,nan,20,5,1", r"l\.csv:2: a visible ball needs"),
        ("-1,,,,0", r"l\.csv:2: frame -1"),
    ]:
        labels.write_text(f"frame,u,v,radius_px,visible\n{row}\n")
        with pytest.raises(ValueError, match=problem):
            read_video_labels(labels)


def test_labels_without_their_columns_or_not_text_name_the_file(tmp_path) -> None:
    labels = tmp_path / "l.csv"
    labels.write_text("frame,x,y,r,visible\n0,1,2,3,1\n")
    with pytest.raises(ValueError, match=r"l\.csv:1: .*missing: u, v, radius_px"):
        read_video_labels(labels)
    labels.write_bytes(b"\x00\x00\xc2\xff\xfe binary")
    with pytest.raises(ValueError, match=r"l\.csv: not a CSV text file"):
        read_video_labels(labels)


def test_a_missing_video_is_a_user_error(tmp_path, capsys) -> None:
    labels = tmp_path / "l.csv"
    labels.write_text("frame,u,v,radius_px,visible\n")
    assert main(["eval-video", str(tmp_path / "none.mp4"), "--labels", str(labels)]) == 2
    assert "no such video" in capsys.readouterr().err


def test_labels_of_none_of_the_videos_frames_are_a_user_error(tmp_path, capsys) -> None:
    video = tmp_path / "v.mp4"
    writer = cv2.VideoWriter(str(video), cv2.VideoWriter_fourcc(*"mp4v"), 10.0, (64, 48))
    for _ in range(5):
        writer.write(np.zeros((48, 64, 3), np.uint8))
    writer.release()
    labels = tmp_path / "l.csv"
    labels.write_text("frame,u,v,radius_px,visible\n2000,10,20,5,1\n2001,,,,0\n")
    args = ["eval-video", str(video), "--labels", str(labels), "--out", str(tmp_path / "o")]
    assert main(args) == 2
    assert "none of the 5 frames of" in capsys.readouterr().err


@pytest.mark.slow
def test_ball2_scored_by_one_command(tmp_path, capsys) -> None:
    """The real video (skipped without ../shared/data). The shipped network was trained on
    ball2's frames too: this is the figure the stop hook reads, not a held-out one (the
    cross-day figures are `tracklens train`'s, in docs/RESULTS.md)."""
    video = DATA / "ball2.mp4"
    if not video.is_file():
        pytest.skip(f"real data not available: {video} is absent (../shared/data beside the repo)")
    args = ["eval-video", str(video), "--labels", str(DATA / "ball2.labels.csv")]
    args += ["--camera-config", str(REPO / "configs" / "ball2.toml"), "--out", str(tmp_path)]
    assert main(args) == 0
    report = json.loads((tmp_path / "video.json").read_text())
    print(f"\nball2: {capsys.readouterr().out}")
    assert report["visible"] > 600 and report["hidden"] > 50
    # Measured: 96.6 % hits, 19.6 % false (frames labelled hidden in the hand, where part of
    # the ball still shows); the targets are 90 % and 2 % (docs/RESULTS.md).
    assert report["hit_rate"] >= 0.85
    assert report["tracked_rate"] >= 0.9
    assert report["false_rate"] <= 0.3
    lines = [json.loads(line) for line in (tmp_path / "frames.jsonl").read_text().splitlines()]
    assert len(lines) == report["visible"] + report["hidden"]
    assert sum(line["verdict"] == "false" for line in lines) == report["false"]
    assert (tmp_path / "misses.png").is_file()


def test_each_labelled_frame_has_a_verdict_in_eval_images_words(tmp_path) -> None:
    labels = {0: Circle(100, 100, 10), 1: Circle(100, 100, 10), 2: None, 3: None}
    path = tmp_path / "t.csv"
    with path.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["frame", "detected", "u", "v", "radius_px", "state", "confidence", "clipped"])
        w.writerows(
            [
                (0, "1", "104", "100", "9.5", "tracking", "0.97", "0"),
                (1, "1", "150", "100", "9.0", "coasting", "0.40", "0"),  # 50 px off: a miss
                (2, "1", "3", "100", "", "tracking", "", "1"),  # no radius, no score
                (3, "0", "", "", "", "searching", "", ""),
                (7, "0", "", "", "", "searching", "", ""),  # no label row
            ]
        )
    verdicts, unlabelled = frame_verdicts(labels, path)
    assert [v.verdict for v in verdicts] == ["hit", "miss", "false", "no ball"]
    assert unlabelled == 1
    assert score_verdicts(verdicts, unlabelled) == score_tracks(labels, path)
    lines = [verdict_line(v) for v in verdicts]
    assert lines[0] == {
        "frame": 0,
        "verdict": "hit",
        "state": "tracking",
        "label": [100, 100, 10],
        "detection": [104, 100, 9.5],
        "confidence": 0.97,
        "clipped": False,
        "colour": "",
    }
    assert lines[2]["detection"] == [3, 100, None] and lines[2]["clipped"] is True
    assert lines[3]["detection"] is None and lines[3]["label"] is None
    json.dumps(lines)  # every line is JSON as it stands


def test_the_colours_in_use_span_by_span(tmp_path) -> None:
    """Which colour the run tracked in from which frame, and how those frames went: a search
    that takes the hand's hue after a loss shows as a span of misses in the hand's colour."""
    labels = {f: Circle(100, 100, 10) for f in range(6)} | {6: None}
    path = tmp_path / "t.csv"
    with path.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["frame", "detected", "u", "v", "state", "hue_lo", "hue_hi"])
        w.writerows(
            [
                (0, "0", "", "", "searching", "", ""),
                (1, "1", "101", "100", "tracking", "29", "48"),
                (2, "1", "99", "100", "tracking", "29", "48"),
                (3, "1", "160", "130", "tracking", "13", "25"),  # the hand
                (4, "1", "170", "140", "tracking", "13", "25"),
                (5, "1", "100", "100", "tracking", "29", "48"),  # the ball's colour back
                (6, "1", "10", "10", "tracking", "29", "48"),  # no ball labelled: false
            ]
        )
    verdicts, _ = frame_verdicts(labels, path)
    assert verdict_line(verdicts[3])["colour"] == "13-25"
    assert colour_spans(verdicts) == [
        ColourSpan("", 0, 0, hits=0, misses=1, false=0),
        ColourSpan("29-48", 1, 2, hits=2, misses=0, false=0),
        ColourSpan("13-25", 3, 4, hits=0, misses=2, false=0),
        ColourSpan("29-48", 5, 6, hits=1, misses=0, false=1),
    ]
    assert colour_spans(verdicts)[2].describe() == "13-25 on frames 3-4 (0 hits, 2 misses, 0 false)"


def _disc_video(path: Path, centres: list[tuple[int, int]]) -> Path:
    """An orange disc (radius 30) on a grey wall, one frame per centre."""
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 30.0, (640, 480))
    for u, v in centres:
        image = np.full((480, 640, 3), 170, np.uint8)
        cv2.circle(image, (u, v), 30, (20, 110, 230), -1)
        writer.write(image)
    writer.release()
    return path


def test_eval_video_writes_its_rows_each_frame_s_verdict_and_a_sheet_of_misses(
    tmp_path, capsys
) -> None:
    centres = [(200 + 10 * i, 240) for i in range(12)]
    video = _disc_video(tmp_path / "v.avi", centres)
    labels = tmp_path / "v.labels.csv"
    rows = ["frame,u,v,radius_px,visible"]
    rows += [f"{i},{u},{v},30,1" for i, (u, v) in enumerate(centres[:10])]
    rows += ["10,600,40,20,1", "11,600,40,20,1"]  # labelled where there is no ball: misses
    labels.write_text("\n".join(rows) + "\n")
    out = tmp_path / "out"
    args = ["eval-video", str(video), "--labels", str(labels), "--out", str(out)]
    args += ["--camera-config", str(REPO / "configs" / "ball2.toml")]
    assert main(args) == 0
    report = json.loads((out / "video.json").read_text())
    lines = [json.loads(line) for line in (out / "frames.jsonl").read_text().splitlines()]
    assert [line["frame"] for line in lines] == list(range(12))
    assert sum(line["verdict"] == "hit" for line in lines) == report["hits"]
    assert [line["verdict"] for line in lines[10:]] == ["miss", "miss"]
    spans = report["colours"]  # the colours in use, span by span, over every labelled frame
    assert spans[0]["first"] == 0 and spans[-1]["last"] == 11
    assert all(a["last"] + 1 == b["first"] for a, b in itertools.pairwise(spans))
    assert sum(span["hits"] for span in spans) == report["hits"]
    assert sum(span["misses"] for span in spans) == 12 - report["hits"]
    assert "colours in use:" in capsys.readouterr().out
    with (out / "tracks.csv").open(newline="") as f:
        assert len(list(csv.DictReader(f))) == 12  # the run's own rows, kept beside the figures
    sheet = cv2.imread(str(out / "misses.png"))
    assert sheet is not None and sheet.shape[0] >= TILE
