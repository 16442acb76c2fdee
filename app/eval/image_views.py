"""What `tracklens eval-images` shows besides its table: a contact sheet PNG of the misses and
false detections, and a `.rrd` with every image, its ball boxes, candidates and their scores."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import cv2
import numpy as np
import rerun as rr
from tracklens.app.eval.images import ImageOutcome

TILE = 220  # px, each of a tile's two panels
BOX_BGR = (0, 220, 0)  # labelled ball box
CHOSEN_BGR = (0, 0, 255)  # the chosen blob
CANDIDATE_RGB = (255, 200, 0)
CHOSEN_RGB = (255, 40, 40)


def zoom_panel(image: np.ndarray, centre: tuple[float, float], half: int) -> np.ndarray:
    """A TILE x TILE zoom of `image` round `centre`, the border repeated outside it."""
    u, v = centre
    to_image = np.array([[2 * half / TILE, 0, u - half], [0, 2 * half / TILE, v - half]])
    return cv2.warpAffine(
        image,
        cv2.invertAffineTransform(to_image),
        (TILE, TILE),
        flags=cv2.INTER_NEAREST,
        borderMode=cv2.BORDER_CONSTANT,
    )


def _tile(r: ImageOutcome) -> np.ndarray:
    """The whole image (left) and a zoom (right) on the ball box, or on the false choice."""
    image = cv2.imread(r.path)
    if image is None:
        raise ValueError(f"{r.path}: not a readable image")
    thick = max(1, round(max(image.shape[:2]) / 300))
    for x0, y0, x1, y1 in r.boxes:
        cv2.rectangle(image, (int(x0), int(y0)), (int(x1), int(y1)), BOX_BGR, thick)
    if r.chosen is not None and r.chosen_radius is not None:
        centre = (round(r.chosen[0]), round(r.chosen[1]))
        cv2.circle(image, centre, max(2, round(r.chosen_radius)), CHOSEN_BGR, thick)
    h, w = image.shape[:2]
    scale = TILE / max(h, w)
    whole = np.zeros((TILE, TILE, 3), np.uint8)
    small = cv2.resize(image, (round(w * scale), round(h * scale)), interpolation=cv2.INTER_AREA)
    whole[: small.shape[0], : small.shape[1]] = small
    if r.boxes:
        x0, y0, x1, y1 = r.boxes[0]
        focus, half = ((x0 + x1) / 2, (y0 + y1) / 2), int(max(24, 3 * max(x1 - x0, y1 - y0)))
    else:
        assert r.chosen is not None and r.chosen_radius is not None
        focus, half = r.chosen, int(max(24, 6 * r.chosen_radius))
    tile = np.hstack([whole, zoom_panel(image, focus, half)])
    confidence = "" if r.confidence is None else f" p={r.confidence:.2f}"
    text = f"{r.verdict}{confidence} {r.session}/{r.name}"[:52]
    cv2.rectangle(tile, (0, 0), (tile.shape[1], 16), (0, 0, 0), -1)
    cv2.putText(tile, text, (3, 12), cv2.FONT_HERSHEY_SIMPLEX, 0.38, (255, 255, 255), 1)
    return tile


def contact_sheet(results: Sequence[ImageOutcome], path: Path, columns: int = 3) -> int:
    """Write a PNG of every miss and false detection; returns how many it shows (0: no file)."""
    bad = [r for r in results if r.verdict in ("miss", "false")]
    if not bad:
        return 0
    write_grid([_tile(r) for r in bad], columns, path)
    return len(bad)


def write_grid(tiles: Sequence[np.ndarray], columns: int, path: Path) -> None:
    """Write `tiles` (of one size) as a PNG, `columns` a row, the last row padded black."""
    blank = np.zeros_like(tiles[0])
    rows = [
        np.hstack([*tiles[i : i + columns], *[blank] * (columns - len(tiles[i : i + columns]))])
        for i in range(0, len(tiles), columns)
    ]
    cv2.imwrite(str(path), np.vstack(rows))


def write_rrd(per_mode: dict[str, list[ImageOutcome]], path: Path) -> None:
    """Every image on an `image` timeline: the picture, its ball boxes, and per mode each
    candidate's circle labelled with its score (its confidence in the learned mode) and the
    chosen one, with the verdict in a text log."""
    rec = rr.RecordingStream("tracklens_eval_images")
    rec.save(path)
    first = next(iter(per_mode.values()))
    for i, item in enumerate(first):
        rec.set_time("image", sequence=i)
        rec.log("image", rr.EncodedImage(path=item.path))
        if item.boxes:
            b = np.array(item.boxes)
            rec.log(
                "image/ball_boxes",
                rr.Boxes2D(array=b, array_format=rr.Box2DFormat.XYXY, colors=[0, 220, 0]),
            )
        else:
            rec.log("image/ball_boxes", rr.Clear(recursive=False))
        for mode, results in per_mode.items():
            r = results[i]
            _log_candidates(rec, f"image/{mode}", r)
            rec.log(f"verdicts/{mode}", rr.TextLog(f"{r.session}/{r.name}: {r.verdict}"))
    rec.flush()


def _log_candidates(rec: rr.RecordingStream, path: str, r: ImageOutcome) -> None:
    if r.candidates:
        centres = np.array([c.centre for c in r.candidates])
        radii = np.array([c.radius for c in r.candidates])
        labels = [
            f"{c.confidence:.2f}" if c.confidence is not None else f"{c.score:.2f}"
            for c in r.candidates
        ]
        rec.log(
            f"{path}/candidates",
            rr.Ellipses2D(
                centers=centres,
                half_sizes=np.stack([radii, radii], axis=1),
                labels=labels,
                colors=CANDIDATE_RGB,
                show_labels=False,
            ),
        )
    else:
        rec.log(f"{path}/candidates", rr.Clear(recursive=False))
    if r.chosen is not None and r.chosen_radius is not None:
        label = r.verdict if r.confidence is None else f"{r.verdict} {r.confidence:.2f}"
        rec.log(
            f"{path}/chosen",
            rr.Ellipses2D(
                centers=[r.chosen],
                half_sizes=[[r.chosen_radius, r.chosen_radius]],
                labels=[label],
                colors=CHOSEN_RGB,
            ),
        )
    else:
        rec.log(f"{path}/chosen", rr.Clear(recursive=False))
