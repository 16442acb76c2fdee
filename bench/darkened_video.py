"""The labelled hand-held video made darker: how the ball run holds up in a dimmer room.

Run: `.venv/bin/python -m bench.darkened_video [--gains 0.5,0.55,0.6,0.7,1.0] [--noise 2]
[--lamp 0.003] [--saturation 0.6] [--ball-hue -35]
[--config TOML] [--hd] [--keep DIR]` (defaults: ball2.mp4 of the shared data, its labels,
configs/ball2.toml, the shipped network; `--config` as for `tracklens run`; `--keep` keeps the
copies, to look at with `tracklens eval-video COPY --labels ... --out ...`). Each
gain scales every pixel of every frame (a darker exposure: the wall drops out of the "white"
background colour below V 120, the ball towards the sweep's V bound of 50); `--noise` adds
Gaussian noise of that many grey levels after it (the sensor's noise, no darker in a darker
room); `--lamp` draws a white disc of that share of the frame in its top left corner (a lamp
in view, as bright in a dark room as in a lit one); `--saturation` scales every pixel's S
before the gain (a paler ball, a washed-out camera); `--ball-hue` turns the hue of the labelled
ball's own pixels by that many OpenCV hues (not the fingers round it: `recoloured`), first,
on every frame that shows it (the labelled ones, and the hidden ones beside them that still show
part of it: `bridged`), and `--ball-saturation` scales its S (a ball of another colour in the
same hand: -35 makes ball2's yellow-green ball orange, the skin's hue, and its S of 94 is the
skin's, 104; a real orange ball is more saturated); `--hd` writes the copy at 1280x720, each
frame scaled by 2 and its middle 720 rows kept (another camera's size and framing; the labels
mapped the same way, a ball whose centre leaves the frame counted as hidden). The copy goes
through `tracklens eval-video` (which scales the camera config to the copy's size) and its
figures are printed, one line a gain.
"""

from __future__ import annotations

import argparse
import contextlib
import csv
import itertools
import math
import tempfile
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
from tracklens.app.eval.ballness_data import Circle, read_video_labels
from tracklens.app.eval.video import eval_video
from tracklens.drivers.video import video_size
from tracklens.pipelines.ball.acd.hues import circular_median_hue, hue_offsets
from tracklens.pipelines.ball.exposure import exposed

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared" / "data" / "ball_videos"


HD = (1280, 720)


def hd_crop(size: tuple[int, int]) -> tuple[float, int]:
    """(scale, rows cropped off the top) that turn a frame of `size` into `HD`'s middle rows."""
    scale = max(HD[0] / size[0], HD[1] / size[1])
    return scale, round((size[1] * scale - HD[1]) / 2)


def hd_labels(labels: Path, size: tuple[int, int], out: Path) -> None:
    """`labels` (frame,u,v,radius_px,visible) mapped as `hd_crop` maps the frames."""
    scale, top = hd_crop(size)
    with labels.open(newline="") as f, out.open("w", newline="") as g:
        writer = csv.writer(g)
        writer.writerow(["frame", "u", "v", "radius_px", "visible"])
        for row in csv.DictReader(f):
            if row["visible"] != "1":
                writer.writerow([row["frame"], "", "", "", 0])
                continue
            u, v = float(row["u"]) * scale, float(row["v"]) * scale - top
            inside = 0 <= u < HD[0] and 0 <= v < HD[1]
            r = float(row["radius_px"]) * scale
            writer.writerow([row["frame"], f"{u:.1f}", f"{v:.1f}", f"{r:.1f}", int(inside)])


def opened_video(video: Path) -> tuple[cv2.VideoCapture, tuple[int, int], float]:
    """`video` opened: its capture, (width, height) and frame rate; SystemExit naming it where
    it cannot be read."""
    cap = cv2.VideoCapture(str(video))
    if not cap.isOpened():
        raise SystemExit(f"{video}: not a readable video")
    size = (int(cap.get(cv2.CAP_PROP_FRAME_WIDTH)), int(cap.get(cv2.CAP_PROP_FRAME_HEIGHT)))
    return cap, size, cap.get(cv2.CAP_PROP_FPS)


def darkened(
    video: Path,
    gain: float,
    noise: float,
    lamp: float,
    out: Path,
    hd: bool = False,
    saturation: float = 1.0,
    ball_hue: int = 0,
    balls: dict[int, BallOnFrame] | None = None,
    ball_saturation: float = 1.0,
) -> float:
    """`video` with its ball's hue turned by `ball_hue` and its S scaled by `ball_saturation`
    (`recoloured`, at each frame's circle in `balls`), every pixel's S scaled by `saturation`, then
    every pixel by `gain`, `noise` grey levels of Gaussian noise added and a white disc of
    `lamp` times its area drawn (at `HD`'s size where `hd`), written to `out`; the last frame's
    median V."""
    cap, source, fps = opened_video(video)
    scale, top = hd_crop(source)
    size = HD if hd else source
    writer = cv2.VideoWriter(str(out), cv2.VideoWriter_fourcc(*"mp4v"), fps, size)
    hues = {} if balls is None else labelled_hues(video, balls)
    rng = np.random.default_rng(0)
    frame = None
    index = -1
    while True:
        ok, image = cap.read()
        if not ok:
            break
        index += 1
        ball = None if balls is None else balls.get(index)
        hue = None if ball is None else hues.get(ball.hue_frame)
        if ball is not None and (hue is not None or ball.hue_frame == index):
            image = recoloured(image, ball.circle, ball_hue, ball_saturation, hue, ball.disc)
        if hd:
            image = cv2.resize(image, None, fx=scale, fy=scale, interpolation=cv2.INTER_LINEAR)
            image = image[top : top + HD[1], : HD[0]]
        if saturation != 1.0:
            image = paler(image, saturation)
        frame = exposed(image, gain)  # the pipeline's own scaling, here below 1
        if noise > 0:
            grain = rng.normal(0.0, noise, frame.shape)
            frame = np.clip(np.rint(frame + grain), 0, 255).astype(np.uint8)
        if lamp > 0:
            radius = round(math.sqrt(lamp * size[0] * size[1] / math.pi))
            cv2.circle(frame, (radius + 20, radius + 20), radius, (255, 255, 255), -1)
        writer.write(frame)
    cap.release()
    writer.release()
    if frame is None:
        raise SystemExit(f"{video}: no frames")
    return float(np.median(cv2.cvtColor(frame, cv2.COLOR_BGR2HSV)[..., 2]))


def paler(image: np.ndarray, saturation: float) -> np.ndarray:
    """`image` with every pixel's S scaled by `saturation` (a washed-out camera, a paler ball)."""
    hsv = cv2.cvtColor(image, cv2.COLOR_BGR2HSV)
    hsv[..., 1] = np.clip(np.rint(hsv[..., 1] * saturation), 0, 255).astype(np.uint8)
    return cv2.cvtColor(hsv, cv2.COLOR_HSV2BGR)


BALL_DISC = 1.2  # the recoloured disc against the label's radius (labels are +-3 px): no rim
BALL_HUES = 25  # ... and in it only the pixels this near the ball's own hue: not the hand's
BALL_S = 40  # the ball's own hue: the circular median of its disc's pixels at this S and above


BRIDGED_GAP = 6  # frames labelled hidden between two labelled ones, the ball's circle drawn across
BRIDGED_REACH = 3  # ... and beyond the first and last of a run of labelled frames
BRIDGED_DISC = 2.0  # a bridged circle is a guess: its disc is grown more (the ball moved on)


@dataclass(frozen=True)
class BallOnFrame:
    """Where a copy recolours the ball on one frame: its circle, and the labelled frame whose
    disc gives the ball's own hue (the frame itself, or the nearest labelled one where the
    circle is bridged: a disc partly off the ball would give the hand's)."""

    circle: Circle
    hue_frame: int
    disc: float = BALL_DISC


def bridged(labels: dict[int, Circle | None]) -> dict[int, BallOnFrame]:
    """The ball's circle on every frame a copy recolours: each labelled one, and the frames
    labelled hidden that still show part of the ball (the border cut it, or motion blurred it:
    ball2 647-649, 664-668). Between two labelled frames at most `BRIDGED_GAP` apart the circle is
    interpolated; `BRIDGED_REACH` frames beyond a run's ends it moves on at the run's last
    velocity. For recolouring only: the labels the copy is scored on stay as they are."""
    seen = sorted(f for f, c in labels.items() if c is not None)
    balls = {f: BallOnFrame(c, f) for f, c in labels.items() if c is not None}
    for a, b in itertools.pairwise(seen):
        ca, cb = labels[a], labels[b]
        assert ca is not None and cb is not None
        if 1 < b - a <= BRIDGED_GAP + 1:
            for f in range(a + 1, b):
                t = (f - a) / (b - a)
                circle = Circle(
                    ca.u + t * (cb.u - ca.u), ca.v + t * (cb.v - ca.v), ca.r + t * (cb.r - ca.r)
                )
                balls[f] = BallOnFrame(circle, a if t <= 0.5 else b, BRIDGED_DISC)
    for end, step in [(f, 1) for f in seen] + [(f, -1) for f in seen]:
        before = labels.get(end - step)
        if labels.get(end + step) is not None or before is None:
            continue  # not a run's end, or a run of one frame (no velocity)
        here = labels[end]
        assert here is not None
        du, dv = here.u - before.u, here.v - before.v
        for k in range(1, BRIDGED_REACH + 1):
            f = end + k * step
            if f in labels and f not in balls:
                circle = Circle(here.u + k * du, here.v + k * dv, here.r)
                balls[f] = BallOnFrame(circle, end, BRIDGED_DISC)
    return balls


def labelled_hues(video: Path, balls: dict[int, BallOnFrame]) -> dict[int, float]:
    """The ball's own hue (`own_hue`) on each frame some frame of `balls` takes its hue from:
    a first pass, since a circle bridged back from a run's start takes a later frame's."""
    wanted = {b.hue_frame: balls[b.hue_frame].circle for b in balls.values()}
    cap, _, _ = opened_video(video)
    hues: dict[int, float] = {}
    for index in range(max(wanted, default=-1) + 1):
        ok, image = cap.read()
        if not ok:
            break
        # a grey ball has none: its own frame turns its whole disc, no bridged one does
        if index in wanted and (hue := own_hue(image, wanted[index])) is not None:
            hues[index] = hue
    cap.release()
    return hues


def own_hue(image: np.ndarray, ball: Circle) -> float | None:
    """The ball's own hue: the circular median of its disc's pixels at S `BALL_S` and above
    (None: no such pixel, a grey ball)."""
    hsv = cv2.cvtColor(image, cv2.COLOR_BGR2HSV)
    disc = np.zeros(image.shape[:2], np.uint8)
    cv2.circle(disc, (round(ball.u), round(ball.v)), round(ball.r), 255, -1)
    own = hsv[..., 0][(disc > 0) & (hsv[..., 1] >= BALL_S)]
    return round(circular_median_hue(own)) if own.size else None


def recoloured(
    image: np.ndarray,
    ball: Circle,
    shift: int,
    saturation: float,
    hue: float | None = None,
    disc_scale: float = BALL_DISC,
) -> np.ndarray:
    """`image` with the ball's pixels turned by `shift` hues, their S scaled by `saturation`:
    the pixels in `ball`'s disc grown by `disc_scale` within `BALL_HUES` of the ball's own hue
    (`hue`, else `own_hue` of this disc), so that the fingers round a held ball keep theirs, as
    round a ball of another colour. A ball with no such pixel (grey) has its whole grown disc
    turned."""
    if hue is None:
        hue = own_hue(image, ball)
    hsv = cv2.cvtColor(image, cv2.COLOR_BGR2HSV)
    hues, sat = hsv[..., 0], hsv[..., 1]
    disc = np.zeros(image.shape[:2], np.uint8)
    cv2.circle(disc, (round(ball.u), round(ball.v)), round(disc_scale * ball.r), 255, -1)
    inside = disc > 0
    if hue is not None:
        off = hue_offsets(hues.astype(np.int32), round(hue))
        inside &= np.abs(off) <= BALL_HUES
    hues[inside] = ((hues[inside].astype(np.int32) + shift) % 180).astype(np.uint8)
    sat[inside] = np.clip(np.rint(sat[inside] * saturation), 0, 255).astype(np.uint8)
    return cv2.cvtColor(hsv, cv2.COLOR_HSV2BGR)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--video", type=Path, default=DATA / "ball2.mp4")
    parser.add_argument("--labels", type=Path, default=DATA / "ball2.labels.csv")
    parser.add_argument("--camera-config", type=Path, default=ROOT / "configs" / "ball2.toml")
    parser.add_argument("--gains", default="0.5,0.55,0.6,0.7,1.0")
    parser.add_argument("--noise", type=float, default=0.0, help="grey levels (default 0)")
    parser.add_argument("--lamp", type=float, default=0.0, help="share of the frame (default 0)")
    parser.add_argument(
        "--config", type=Path, help="pipeline TOML, as for run (another network: [ball.acd] model)"
    )
    parser.add_argument("--saturation", type=float, default=1.0, help="S scale (default 1)")
    parser.add_argument("--hd", action="store_true", help="the copy at 1280x720 (its middle)")
    parser.add_argument(
        "--ball-hue", type=int, default=0, help="OpenCV hues the ball's own pixels turn (default 0)"
    )
    parser.add_argument(
        "--ball-saturation", type=float, default=1.0, help="the ball's S scale (default 1)"
    )
    parser.add_argument(
        "--keep",
        type=Path,
        metavar="DIR",
        help="write the copies, each run's rows (NAME.tracks.csv) and --hd's labels into DIR"
        " and keep them, to look at with eval-video --out (default: a temporary folder,"
        " removed)",
    )
    args = parser.parse_args(argv)
    rows = []
    recolour = args.ball_hue != 0 or args.ball_saturation != 1.0
    balls = bridged(read_video_labels(args.labels)) if recolour else None
    with contextlib.ExitStack() as stack:
        if args.keep is None:
            folder = Path(
                stack.enter_context(tempfile.TemporaryDirectory(prefix="tracklens-dark-"))
            )
        else:
            folder = args.keep
            folder.mkdir(parents=True, exist_ok=True)
        labels = args.labels
        if args.hd:
            size = video_size(args.video)
            if size is None:
                raise SystemExit(f"{args.video}: not a readable video")
            labels = folder / f"{args.video.stem}-hd.labels.csv"
            hd_labels(args.labels, size, labels)
        for gain in (float(g) for g in args.gains.split(",")):
            copy = folder / f"{args.video.stem}-x{gain:g}.mp4"
            median_v = darkened(
                args.video,
                gain,
                args.noise,
                args.lamp,
                copy,
                args.hd,
                args.saturation,
                args.ball_hue,
                balls,
                args.ball_saturation,
            )
            tracks = copy.with_suffix(".tracks.csv")
            score = eval_video(copy, labels, args.camera_config, args.config, tracks).score
            rows.append((gain, median_v, score))
            if args.keep is not None:
                print(f"kept {copy} (labels: {labels}; the run's rows: {tracks})")
    print("| gain | median V (last frame) | within one radius | a track running | false |")
    print("| --- | --- | --- | --- | --- |")
    for gain, median_v, s in rows:
        print(
            f"| {gain:g} | {median_v:.0f} | {s.hits}/{s.visible} ({s.hit_rate:.1%}) "
            f"| {s.tracked}/{s.visible} | {s.false}/{s.hidden} |"
        )


if __name__ == "__main__":
    main()
