"""The labelled hand-held video at a lower frame rate, with the ball farther off, or turned.

Run: `.venv/bin/python -m bench.reframed_video [--stride 2] [--shrink 0.5] [--roll 10]
[--turn 90] [--config TOML]`
(defaults: ball2.mp4 of the shared data, its labels, configs/ball2.toml, the shipped network).
`--stride N` keeps every Nth frame and writes the copy at 1/N of the frame rate (a slower
camera: the ball moves N times as far between frames). `--shrink F` scales every frame by F and
lays it in the middle of a frame of the original size, filled with the mean colour of the
scaled frame's edges (the same scene seen from farther off: the ball F times as small, the wall
round it). `--roll D` turns every frame by D degrees
anticlockwise about its centre, the corners filled as for `--shrink` (a camera held tilted;
a ball whose centre leaves the frame is labelled hidden).
`--turn 90|180|270` turns every frame clockwise by that many degrees (a camera
rolled on its mount, or held upright: 90 and 270 make a 480x640 video); with `--told` the camera
config says so (`[camera] turn_deg`), and the run turns the frames back. The labels are mapped
the same way. The copy goes through `tracklens eval-video`
and its figures are printed.
"""

from __future__ import annotations

import argparse
import csv
import tempfile
from pathlib import Path

import cv2
import numpy as np
from tracklens.app.eval.ballness_data import Circle, read_video_labels
from tracklens.app.eval.video import eval_video
from tracklens.app.sources.upright import turned_size, upright_point

from bench.darkened_video import opened_video

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared" / "data" / "ball_videos"


def shrunk(image: np.ndarray, factor: float) -> np.ndarray:
    """`image` scaled by `factor` (< 1) in the middle of a frame of its size, the rest filled
    with the mean colour of the scaled image's edges."""
    h, w = image.shape[:2]
    small = cv2.resize(image, (round(w * factor), round(h * factor)), interpolation=cv2.INTER_AREA)
    out = np.empty_like(image)
    out[:] = np.rint(edge_colour(small)).astype(np.uint8)
    x0, y0 = shrink_offset(w, h, factor)
    out[y0 : y0 + small.shape[0], x0 : x0 + small.shape[1]] = small
    return out


def edge_colour(image: np.ndarray) -> np.ndarray:
    """The mean BGR of the image's outermost rows and columns (the wall round the scene)."""
    return np.concatenate([image[0], image[-1], image[:, 0], image[:, -1]]).mean(axis=0)


def shrink_offset(width: int, height: int, factor: float) -> tuple[int, int]:
    """The top left pixel of the scaled image in `shrunk`'s frame."""
    return (width - round(width * factor)) // 2, (height - round(height * factor)) // 2


def shrunk_ball(ball: Circle, width: int, height: int, factor: float) -> Circle:
    """A label mapped as `shrunk` maps its frame (pixel centres: u + 0.5 scales)."""
    x0, y0 = shrink_offset(width, height, factor)
    return Circle(
        (ball.u + 0.5) * factor - 0.5 + x0, (ball.v + 0.5) * factor - 0.5 + y0, ball.r * factor
    )


def roll_matrix(width: int, height: int, degrees: float) -> np.ndarray:
    """The 2x3 map of `rolled`: `degrees` anticlockwise about the frame's centre."""
    return cv2.getRotationMatrix2D(((width - 1) / 2, (height - 1) / 2), degrees, 1.0)


def rolled(image: np.ndarray, degrees: float) -> np.ndarray:
    """`image` turned `degrees` anticlockwise about its centre, the corners the mean colour of
    its edges."""
    h, w = image.shape[:2]
    fill = tuple(float(c) for c in edge_colour(image))
    return cv2.warpAffine(
        image, roll_matrix(w, h, degrees), (w, h), borderMode=cv2.BORDER_CONSTANT, borderValue=fill
    )


def rolled_ball(ball: Circle, width: int, height: int, degrees: float) -> Circle:
    """A label mapped as `rolled` maps its frame."""
    u, v = roll_matrix(width, height, degrees) @ np.array([ball.u, ball.v, 1.0])
    return Circle(float(u), float(v), ball.r)


TURNS = {90: cv2.ROTATE_90_CLOCKWISE, 180: cv2.ROTATE_180, 270: cv2.ROTATE_90_COUNTERCLOCKWISE}


def turned_ball(ball: Circle, width: int, height: int, degrees: int) -> Circle:
    """A label of a `width` x `height` frame, mapped as `cv2.rotate` turns the frame clockwise
    by `degrees`: where a frame sent turned by -`degrees` has it once upright."""
    return Circle(*upright_point(ball.u, ball.v, width, height, -degrees % 360), ball.r)


def reframed(
    video: Path,
    balls: dict[int, Circle | None],
    stride: int,
    shrink: float,
    out: Path,
    out_labels: Path,
    turn: int = 0,
    roll: float = 0.0,
) -> None:
    """`video` with every `stride`th frame kept (at 1/`stride` of its frame rate), each
    `shrunk` by `shrink` (1: as it is), `rolled` by `roll` degrees, then turned clockwise by
    `turn` degrees, written to `out`; its labels to `out_labels`."""
    cap, size, fps = opened_video(video)
    out_size = turned_size(*size, turn)
    writer = cv2.VideoWriter(str(out), cv2.VideoWriter_fourcc(*"mp4v"), fps / stride, out_size)
    with out_labels.open("w", newline="") as f:
        rows = csv.writer(f)
        rows.writerow(["frame", "u", "v", "radius_px", "visible"])
        index = -1
        while True:
            ok, image = cap.read()
            if not ok:
                break
            index += 1
            if index % stride:
                continue
            if shrink != 1.0:
                image = shrunk(image, shrink)
            if roll:
                image = rolled(image, roll)
            writer.write(cv2.rotate(image, TURNS[turn]) if turn else image)
            if index not in balls:
                continue
            ball = balls[index]
            if ball is None:
                rows.writerow([index // stride, "", "", "", 0])
                continue
            if shrink != 1.0:
                ball = shrunk_ball(ball, size[0], size[1], shrink)
            if roll:
                ball = rolled_ball(ball, size[0], size[1], roll)
                if not (0 <= ball.u < size[0] and 0 <= ball.v < size[1]):  # rolled out of view
                    rows.writerow([index // stride, "", "", "", 0])
                    continue
            ball = turned_ball(ball, size[0], size[1], turn)
            rows.writerow([index // stride, f"{ball.u:.1f}", f"{ball.v:.1f}", f"{ball.r:.1f}", 1])
    cap.release()
    writer.release()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--video", type=Path, default=DATA / "ball2.mp4")
    parser.add_argument("--labels", type=Path, default=DATA / "ball2.labels.csv")
    parser.add_argument("--camera-config", type=Path, default=ROOT / "configs" / "ball2.toml")
    parser.add_argument("--stride", type=int, default=1, help="keep every Nth frame (default 1)")
    parser.add_argument("--shrink", type=float, default=1.0, help="frame scale, <= 1 (default 1)")
    parser.add_argument(
        "--turn", type=int, default=0, choices=(0, *TURNS), help="degrees clockwise (default 0)"
    )
    parser.add_argument("--roll", type=float, default=0.0, help="degrees anticlockwise")
    parser.add_argument("--told", action="store_true", help="the camera config says --turn")
    parser.add_argument(
        "--config", type=Path, help="pipeline TOML, as for run (another network: [ball.acd] model)"
    )
    args = parser.parse_args()
    if args.stride < 1 or not 0.0 < args.shrink <= 1.0:
        raise SystemExit("--stride must be 1 or more, --shrink in (0, 1]")
    with tempfile.TemporaryDirectory(prefix="tracklens-reframed-") as tmp:
        copy, labels = Path(tmp) / "copy.mp4", Path(tmp) / "copy.labels.csv"
        balls = read_video_labels(args.labels)
        reframed(args.video, balls, args.stride, args.shrink, copy, labels, args.turn, args.roll)
        camera = args.camera_config
        if args.told:
            camera = Path(tmp) / "turned.toml"
            text = args.camera_config.read_text()
            if "[camera]\n" not in text:
                raise SystemExit(f"{args.camera_config}: no [camera] table to add turn_deg to")
            told_text = text.replace("[camera]\n", f"[camera]\nturn_deg = {args.turn}\n", 1)
            camera.write_text(told_text)
        s = eval_video(copy, labels, camera, args.config, Path(tmp) / "tracks.csv").score
    told = " (the camera config says so)" if args.told else ""
    print(
        f"stride {args.stride}, shrink {args.shrink:g}, rolled {args.roll:g} degrees,"
        f" turned {args.turn} degrees{told}:"
    )
    print(
        f"within one radius {s.hits}/{s.visible} ({s.hit_rate:.1%}), the ball's size {s.sized}, "
        f"a track running {s.tracked}/{s.visible}, false {s.false}/{s.hidden}"
    )


if __name__ == "__main__":
    main()
