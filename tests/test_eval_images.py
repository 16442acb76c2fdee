"""`tracklens eval-images` on a folder made here: simulator stills with YOLO labels computed from
their truth, in two sessions, with a known answer by construction."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import pytest
from tracklens.app.cli import main
from tracklens.app.eval.images import ball_boxes, find_labelled_images, score_folder
from tracklens.drivers.sim import render_still

from tests.rrd import Recording


def _label(truth, w: int, h: int, shift_px: float = 0.0) -> str:
    """The YOLO line of the ball's box from its truth, moved right by `shift_px`."""
    side = 2.0 * truth.radius_px
    return f"0 {(truth.u + shift_px) / w:.6f} {truth.v / h:.6f} {side / w:.6f} {side / h:.6f}"


def _write(folder: Path, name: str, distance: float, hue: int, label: str | None) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    still = render_still(distance, 5.0, ball_hue=hue, seed=3)
    cv2.imwrite(str(folder / f"{name}.png"), still.image)
    h, w = still.image.shape[:2]
    lines = ["1 0.9 0.9 0.05 0.05"]  # an obstacle: not a ball
    if label == "ball":
        lines.append(_label(still.truth, w, h))
    elif label == "elsewhere":
        lines.append(_label(still.truth, w, h, shift_px=150.0))
    (folder / f"{name}.txt").write_text("\n".join(lines) + "\n")


@pytest.fixture(scope="module")
def labelled(tmp_path_factory) -> Path:
    """Session a: a red and a cyan ball, correctly labelled (2 hits); a ball whose label box is
    elsewhere (a miss and a false detection). Session b: a ball that is not labelled (no ball:
    a false detection), and an image without a label file, which has no ball as YOLO takes it
    (a false detection too). Session c has no label file at all: not annotated, not part of the
    set."""
    root = tmp_path_factory.mktemp("labelled")
    _write(root / "day1" / "a", "red", 2.0, 0, "ball")
    _write(root / "day1" / "a", "cyan", 2.5, 90, "ball")
    _write(root / "day1" / "a", "moved", 2.0, 0, "elsewhere")
    _write(root / "b", "unlabelled_ball", 2.0, 150, None)
    cv2.imwrite(str(root / "b" / "no_label.png"), render_still(2.0, ball_hue=0).image)
    (root / "c").mkdir()
    cv2.imwrite(str(root / "c" / "not_annotated.png"), render_still(2.0, ball_hue=0).image)
    return root


def test_finds_the_labelled_images_of_every_session(labelled):
    found = find_labelled_images(labelled)
    assert [(i.session, i.image.name) for i in found] == [
        ("b", "no_label.png"),
        ("b", "unlabelled_ball.png"),
        ("day1/a", "cyan.png"),
        ("day1/a", "moved.png"),
        ("day1/a", "red.png"),
    ]
    assert [i.labels for i in found if i.image.name == "no_label.png"] == [None]


@pytest.mark.parametrize("mode", ["default", "rules", "literal"])
def test_the_known_answer(labelled, mode):
    m = score_folder(labelled)[0]["modes"][mode]
    total = m["total"]
    assert (total["images"], total["with_ball"], total["hits"]) == (5, 3, 2)
    assert (total["false_detections"], total["misses"]) == (3, 1)
    assert total["hit_rate"] == pytest.approx(2 / 3)
    assert total["false_per_image"] == pytest.approx(3 / 5)
    assert total["ms_per_image"] > 0
    assert m["sessions"]["day1/a"]["hits"] == 2 and m["sessions"]["b"]["with_ball"] == 0
    assert m["sessions"]["b"]["false_detections"] == 2
    assert "c" not in m["sessions"]


def test_cli_prints_the_table_and_writes_json_lines_a_contact_sheet_and_a_recording(
    labelled, tmp_path, capsys
):
    assert main(["eval-images", str(labelled), "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "day1/a" in out and "literal" in out and "default" in out and "rules" in out
    report = json.loads((tmp_path / "images.json").read_text(), parse_constant=_not_json)
    assert report["images"] == 5
    assert report["modes"]["default"]["sessions"]["b"]["hit_rate"] is None  # no ball in b
    assert report["modes"]["default"]["total"]["hits"] == 2
    jsonl = (tmp_path / "images.jsonl").read_text().splitlines()
    lines = [json.loads(x, parse_constant=_not_json) for x in jsonl]
    assert len(lines) == 5 * 3  # every image under every mode
    default = {Path(x["image"]).name: x for x in lines if x["mode"] == "default"}
    assert default["red.png"]["verdict"] == "hit" and default["red.png"]["confidence"] > 0.5
    assert default["moved.png"]["verdict"] == "miss"
    assert default["unlabelled_ball.png"]["verdict"] == "false"
    assert default["red.png"]["radius"] > 3 and len(default["red.png"]["chosen"]) == 2
    sheet = cv2.imread(str(tmp_path / "misses.png"))
    assert sheet is not None and sheet.shape[0] >= 220  # the miss and the false detection
    paths = Recording(tmp_path / "images.rrd").entities()
    assert {"/image", "/image/default/candidates", "/image/default/chosen"} <= paths


def test_no_rrd_writes_the_rest(labelled, tmp_path, capsys):
    (tmp_path / "images.rrd").write_bytes(b"an earlier run's")
    assert main(["eval-images", str(labelled), "--out", str(tmp_path), "--no-rrd"]) == 0
    assert (tmp_path / "images.json").is_file() and (tmp_path / "images.jsonl").is_file()
    assert not (tmp_path / "images.rrd").exists()
    assert "images.rrd" not in capsys.readouterr().out


def _not_json(constant: str) -> None:
    raise ValueError(f"{constant} is not JSON")


def test_a_bad_label_line_names_the_file_and_line(tmp_path):
    bad = tmp_path / "x.txt"
    bad.write_text("0 0.5 0.5 0.1 0.1\n0 0.5 oops 0.1\n")
    with pytest.raises(ValueError, match=r"x\.txt:2: expected 'class cx cy w h'"):
        ball_boxes(bad, 640, 480)


def test_a_folder_without_labelled_images_is_a_user_error(tmp_path, capsys):
    assert main(["eval-images", str(tmp_path)]) == 2
    assert "no labelled images" in capsys.readouterr().err


@pytest.mark.slow
def test_robocup_r5_default_far_above_literal(shared_data):
    """The real folder (skipped without ../shared/data): see tests/test_real_data.py for the
    measured figures (literal 12/75, default 49/75)."""
    modes = score_folder(shared_data("robocup_ml/20230709/r5"))[0]["modes"]
    literal, default = modes["literal"]["total"], modes["rules"]["total"]
    assert literal["with_ball"] == default["with_ball"] == 75
    assert literal["hits"] <= 16 and default["hits"] >= 44
    assert default["false_per_image"] < literal["false_per_image"]
