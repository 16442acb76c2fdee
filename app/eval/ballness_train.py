"""`tracklens train`: the learned ball scorer, trained on ``../shared/data``, validated across days.

1. Every labelled image's blobs, as the learned ACD mode sees them (`ballness_data.py`).
2. Days (and videos) split into `folds` groups of about equal size. For each fold, a network is
   trained on the other folds' days, less a fifth of them held back to calibrate the threshold,
   and on pasted images: for each of its RoboCup images with a ball, one more, a ball of one of
   its days laid on an image of another (`ballness_paste.py`). The fold's own days, never
   trained or tuned on, are then scored image by image: the chosen blob is the most confident
   one if it reaches the threshold. These are the figures reported.
3. The shipped network is trained on every day (and their pasted images), with the threshold
   calibrated on every image's out-of-fold confidence; so are a lost track's threshold
   (`ballness_reacquire.py`) and the small-ball pass's (`ballness_small.py`).

Training needs the optional ``train`` extra (torch, onnx); inference needs neither (OpenCV's
dnn). Every patch's hue is rotated at random each epoch, so the network cannot learn the
training days' ball colours: the colour is the sweep's job.
"""

from __future__ import annotations

import json
import math
import time
import zipfile
from collections import defaultdict
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tracklens.app.eval.ballness_data import (
    THRESHOLDS,
    ImageBlobs,
    LabelledFrame,
    image_blobs,
    is_robocup_day,
    robocup_frames,
    video_frames,
)
from tracklens.app.eval.ballness_figures import (
    Counts,
    by_source,
    count,
    format_counts,
    format_curve,
    small_pass_report,
)
from tracklens.app.eval.ballness_paste import pasted_images
from tracklens.app.eval.ballness_reacquire import of_ball_colour
from tracklens.app.eval.ballness_small import (
    Choice,
    TorchScorer,
    as_written,
    calibrated,
    choice,
)
from tracklens.pipelines.ball.acd import AcdConfig
from tracklens.pipelines.ball.acd.ballness import DEFAULT_MODEL, BallnessMeta, BallnessScorer
from tracklens.pipelines.ball.acd.patches import PATCH_CHANNELS

PATCH_SIZE = 20
CONTEXT = 1.6  # patch half-side / enclosing radius
MAX_BALLS = 4  # per image and epoch: at most this many of its ball blobs ...
NEGATIVES = 12  # ... its best-shaped non-balls ...
RANDOM_NEGATIVES = 8  # ... and this many more drawn at random
IMAGES_PER_BATCH = 12
VIDEO_STRIDE = 3  # every third labelled frame of a video (neighbours are near copies)
FALSE_WEIGHT = 2.0  # calibration: a false detection costs twice a missed ball
# torch's threads while training: a seeded run gives the same weights only at the same thread
# count (1, 2 and 4 threads gave three networks and three fold figures; docs/RESULTS.md), so
# it is fixed rather than the machine's core count
TORCH_THREADS = 2


@dataclass(frozen=True)
class TrainConfig:
    data: Path
    out: Path = DEFAULT_MODEL
    folds: int = 3
    epochs: int = 16
    members: int = 3  # networks averaged (`train_ensemble`)
    seed: int = 0
    # v6: the image without a label file among the ball-less (v5: the background channel)
    cache: Path = Path("out/train/blobs-v6.npz")
    robocup_only: bool = False  # leave the videos out, to score them as never seen
    pasted: float = 1.0  # pasted images (`ballness_paste`) per training image with a ball


def collect(data: Path, cache: Path) -> list[ImageBlobs]:
    """Every labelled image's blobs under `data` (robocup_ml and ball_videos), cached."""
    if cache.is_file():
        try:
            return _load(cache)
        except (OSError, ValueError, KeyError, zipfile.BadZipFile) as e:
            print(f"{cache}: unreadable ({e}), collected again", flush=True)
    config = AcdConfig()
    images = []
    sources = list(robocup_frames(data / "robocup_ml"))
    for video in sorted((data / "ball_videos").glob("*.mp4")):
        labels = video.with_suffix(".labels.csv")
        if labels.is_file():
            sources.extend(video_frames(video, labels, VIDEO_STRIDE))
    for frame, image in sources:
        images.append(image_blobs(image, frame, config, PATCH_SIZE, CONTEXT))
    _save(cache, images)
    return images


def _save(path: Path, images: list[ImageBlobs]) -> None:
    """The cache, written beside `path` and moved over it whole (a stopped run leaves none)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    counts = np.array([len(i.labels) for i in images])
    partial = path.with_name(path.name + ".partial")
    with partial.open("wb") as f:
        np.savez(
            f,
            names=np.array([i.name for i in images]),
            groups=np.array([i.group for i in images]),
            has_ball=np.array([i.has_ball for i in images]),
            counts=counts,
            patches=np.concatenate([i.patches for i in images]),
            size=np.concatenate([i.size for i in images]),
            labels=np.concatenate([i.labels for i in images]),
            hit=np.concatenate([i.hit for i in images]),
        )
    partial.replace(path)


def _load(path: Path) -> list[ImageBlobs]:
    z = np.load(path)
    ends = np.cumsum(z["counts"])
    starts = ends - z["counts"]
    patches, size, labels, hit = z["patches"], z["size"], z["labels"], z["hit"]
    return [
        ImageBlobs(str(n), str(g), bool(b), patches[s:e], size[s:e], labels[s:e], hit[s:e])
        for n, g, b, s, e in zip(z["names"], z["groups"], z["has_ball"], starts, ends, strict=True)
    ]


def split_groups(images: Sequence[ImageBlobs], k: int, seed: int) -> list[set[str]]:
    """`k` sets of groups with about equal numbers of images (largest groups placed first)."""
    sizes: dict[str, int] = defaultdict(int)
    for i in images:
        sizes[i.group] += 1
    rng = np.random.default_rng(seed)
    order = sorted(sizes, key=lambda g: (-sizes[g], rng.random()))
    folds: list[set[str]] = [set() for _ in range(k)]
    load = [0] * k
    for g in order:
        j = int(np.argmin(load))
        folds[j].add(g)
        load[j] += sizes[g]
    return folds


def calibrate(images: Sequence[ImageBlobs], confidences: Sequence[np.ndarray]) -> float:
    """The threshold that maximises hit rate - FALSE_WEIGHT x false rate on `images`."""
    best, best_t = -math.inf, 0.5
    for t in THRESHOLDS:
        c = count(images, confidences, t)
        gain = c.hits / max(1, c.with_ball) - FALSE_WEIGHT * c.false / max(1, c.without_ball)
        if gain > best:
            best, best_t = gain, t
    return best_t


Frames = Sequence[tuple[LabelledFrame, np.ndarray]]


def with_pasted(
    images: Sequence[ImageBlobs], frames: Frames, config: TrainConfig, seed: int
) -> list[ImageBlobs]:
    """`images` and `config.pasted` pasted images for each of them with a ball, pasted from
    and into the RoboCup `frames` of `images`' own days only."""
    groups = {i.group for i in images}
    mine = [(f, image) for f, image in frames if f.group in groups]
    n = round(config.pasted * sum(1 for i in images if i.has_ball and is_robocup_day(i.group)))
    rng = np.random.default_rng(seed)
    return [*images, *pasted_images(mine, n, rng, AcdConfig(), PATCH_SIZE, CONTEXT)]


def train_ensemble(images: Sequence[ImageBlobs], config: TrainConfig, seed: int):
    """`config.members` networks trained from different seeds, as one module whose logit is
    their mean: one network's confidences swing from seed to seed, and with them the calibrated
    threshold (two seeds of the same folds: 376 and 432 of 770 RoboCup images hit)."""
    from tracklens.app.eval.ballness_net import MeanLogit

    members = [train_network(images, config.epochs, seed + 1000 * m) for m in range(config.members)]
    return MeanLogit(members)


def train_network(images: Sequence[ImageBlobs], epochs: int, seed: int):  # -> torch.nn.Module
    """The CNN trained on `images`' labelled blobs (hue-rotated, flipped, brightness-jittered).

    Two losses: each blob's own (binary cross-entropy: is it a ball), and each image's choice
    (a softmax over its blobs and a "no ball" logit fixed at 0, whose target is its balls, or
    "no ball" where it has none): the detector picks the best blob of a frame, so the network
    is taught to rank the ball above that frame's other blobs, not only above blobs in general.
    """
    import torch
    from tracklens.app.eval.ballness_net import BallnessNet, augment

    torch.manual_seed(seed)
    torch.set_num_threads(TORCH_THREADS)
    rng = np.random.default_rng(seed)
    net = BallnessNet()
    batches = epochs * max(1, len(images) // IMAGES_PER_BATCH)
    opt = torch.optim.AdamW(net.parameters(), lr=3e-3, weight_decay=1e-4)
    sched = torch.optim.lr_scheduler.OneCycleLR(opt, max_lr=3e-3, total_steps=batches + 1)
    bce = torch.nn.BCEWithLogitsLoss(reduction="none")
    net.train()
    for _ in range(epochs):
        order = rng.permutation(len(images))
        for s in range(0, len(order) - IMAGES_PER_BATCH + 1, IMAGES_PER_BATCH):
            x, y, valid = _image_batch([images[k] for k in order[s : s + IMAGES_PER_BATCH]], rng)
            n, k = y.shape
            xb = augment(torch.from_numpy(x.reshape(n * k, *x.shape[2:])), rng)
            yb, vb = torch.from_numpy(y), torch.from_numpy(valid)
            logits = net(xb).reshape(n, k)
            own = (bce(logits, yb) * vb).sum() / vb.sum()
            masked = logits.masked_fill(~vb, -1e4)
            with_none = torch.cat([masked, torch.zeros(n, 1)], dim=1)
            target = torch.cat([masked.masked_fill(yb < 0.5, -1e4), torch.zeros(n, 1)], dim=1)
            has_ball = (yb > 0.5).any(dim=1)
            target[has_ball, -1] = -1e4  # an image with a ball: "no ball" is wrong
            choice = (torch.logsumexp(with_none, 1) - torch.logsumexp(target, 1)).mean()
            opt.zero_grad()
            (own + choice).backward()
            opt.step()
            sched.step()
    net.eval()
    return net


def _image_batch(
    images: Sequence[ImageBlobs], rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(patches (n, K, C, S, S), labels (n, K), valid (n, K)) of `images`: each image's balls,
    its best-shaped non-balls and a random draw of the rest, padded to K blobs."""
    k = MAX_BALLS + NEGATIVES + RANDOM_NEGATIVES
    size = images[0].patches.shape[-1]
    x = np.zeros((len(images), k, PATCH_CHANNELS, size, size), np.float32)
    y = np.zeros((len(images), k), np.float32)
    valid = np.zeros((len(images), k), bool)
    for row, i in enumerate(images):
        pos = np.flatnonzero(i.labels == 1)[:MAX_BALLS]
        neg = np.flatnonzero(i.labels == 0)
        rest = neg[NEGATIVES:]
        extra = rng.choice(rest, min(RANDOM_NEGATIVES, len(rest)), replace=False)
        idx = np.concatenate([pos, neg[:NEGATIVES], extra]).astype(int)
        x[row, : len(idx)] = _as_float(i.patches[idx], i.size[idx])
        y[row, : len(pos)] = 1.0
        valid[row, : len(idx)] = True
    return x, y, valid


def _as_float(patches: np.ndarray, size: np.ndarray) -> np.ndarray:
    """Stored patches back to `candidate_patch`'s floats, the size channel put back in."""
    n, _, h, w = patches.shape
    x = np.empty((n, PATCH_CHANNELS, h, w), np.float32)
    pixels = patches / np.float32(255.0) - np.float32(0.5)
    x[:, :3] = pixels[:, :3]
    x[:, 3] = size[:, None, None]
    x[:, 4] = pixels[:, 3]
    return x


def predict(net, images: Sequence[ImageBlobs]) -> list[np.ndarray]:
    """Each image's blob confidences under the torch network."""
    import torch

    out = []
    with torch.no_grad():
        for i in images:
            if len(i.labels) == 0:
                out.append(np.zeros(0))
                continue
            logits = net(torch.from_numpy(_as_float(i.patches, i.size))).squeeze(1).numpy()
            out.append(1.0 / (1.0 + np.exp(-logits.astype(np.float64))))
    return out


@dataclass(frozen=True)
class Fold:
    """One fold of `cross_validate`: its network, the days it was tested and calibrated on,
    and its threshold."""

    net: object  # torch.nn.Module
    test_groups: frozenset[str]
    calib_groups: frozenset[str]
    threshold: float


def cross_validate(
    images: list[ImageBlobs],
    config: TrainConfig,
    frames: Frames = (),
    on_fold: Callable[[Fold], None] | None = None,
) -> tuple[dict[str, Counts], list[float], list[np.ndarray]]:
    """Per group: its figures under a network that never saw its fold's days (at a threshold
    calibrated on a held-back fifth of the other days); the folds' thresholds; and every
    image's out-of-fold confidences (for the shipped network's threshold). `frames` are the
    RoboCup images themselves, pasted into each other within each fold's training days.
    `on_fold` is handed each fold as it is done (`bench.small_ball_pass` scores with it)."""
    per_group: dict[str, Counts] = {}
    thresholds = []
    held_out: dict[int, np.ndarray] = {}
    for k, test_groups in enumerate(split_groups(images, config.folds, config.seed)):
        rest = [i for i in images if i.group not in test_groups]
        calib_groups = split_groups(rest, 5, config.seed + k + 1)[0]
        fit = [i for i in rest if i.group not in calib_groups]
        calib = [i for i in rest if i.group in calib_groups]
        t0 = time.monotonic()
        fit = with_pasted(fit, frames, config, config.seed + 100 + k)
        net = train_ensemble(fit, config, config.seed + k)
        threshold = calibrate(calib, predict(net, calib))
        thresholds.append(threshold)
        if on_fold is not None:
            on_fold(Fold(net, frozenset(test_groups), frozenset(calib_groups), threshold))
        test_index = [n for n, i in enumerate(images) if i.group in test_groups]
        for n, conf in zip(test_index, predict(net, [images[n] for n in test_index]), strict=True):
            held_out[n] = conf
        for group in sorted(test_groups):
            mine = [n for n in test_index if images[n].group == group]
            per_group[group] = count(
                [images[n] for n in mine], [held_out[n] for n in mine], threshold
            )
        c = sum((per_group[g] for g in test_groups), Counts())
        print(
            f"fold {k + 1}/{config.folds}: {len(test_index)} images of {len(test_groups)} days, "
            f"threshold {threshold:.2f}, hits {c.hits}/{c.with_ball}, "
            f"false {c.false}/{c.without_ball} ({time.monotonic() - t0:.0f} s)",
            flush=True,
        )
    return per_group, thresholds, [held_out[n] for n in range(len(images))]


def check_robocup_order(frames: Frames, images: Sequence[ImageBlobs], cache: Path) -> None:
    """`images` must begin with the RoboCup `frames`' own, in their order (`small_choices`
    pairs them): a cache collected from other data is refused."""
    for (frame, _), i in zip(frames, images, strict=False):
        if (frame.name, frame.group) != (i.name, i.group):
            raise SystemExit(f"{cache}: not in robocup_ml's order; remove it")


def small_choices(
    net, frames: Frames, images: Sequence[ImageBlobs], groups: frozenset[str]
) -> list[Choice]:
    """Both passes' choices (`ballness_small`) under `net` on the RoboCup `frames` of `groups`
    (`images` begins with theirs, in the same order)."""
    meta = BallnessMeta(PATCH_SIZE, CONTEXT, 0.0, AcdConfig().background, 0.0)
    scorer = TorchScorer(net, meta)
    pairs = zip(frames, images, strict=False)
    mine = [(f, image, i) for (f, image), i in pairs if f.group in groups]
    confidences = predict(net, [i for _, _, i in mine])
    return [
        choice(scorer, conf, i.hit, f, image)
        for (f, image, i), conf in zip(mine, confidences, strict=True)
    ]


def export(net, path: Path, meta: BallnessMeta, report: dict) -> None:
    """The network as ONNX (batch axis free), its metadata beside it, checked through cv2.dnn."""
    import torch

    # BatchNorm's running statistics, in the graph and in the check below (torch.onnx.export
    # restores the module's mode, and a new wrapper round eval-mode networks is in training)
    net.eval()
    path.parent.mkdir(parents=True, exist_ok=True)
    dummy = torch.zeros(1, PATCH_CHANNELS, meta.patch_size, meta.patch_size)
    torch.onnx.export(
        net,
        (dummy,),
        str(path),
        input_names=["patch"],
        output_names=["logit"],
        dynamic_axes={"patch": {0: "n"}, "logit": {0: "n"}},
        opset_version=17,
        dynamo=False,
    )
    meta_json = {
        "patch_size": meta.patch_size,
        "context": meta.context,
        "threshold": meta.threshold,
        "reacquire_threshold": meta.reacquire_threshold,
        "small_threshold": meta.small_threshold,
        "background": list(meta.background),
        **report,
    }
    path.with_suffix(".json").write_text(json.dumps(meta_json, indent=1) + "\n")
    shape = (3, PATCH_CHANNELS, meta.patch_size, meta.patch_size)
    probe = np.random.default_rng(0).uniform(-0.5, 0.5, shape)
    with torch.no_grad():
        want = 1.0 / (
            1.0 + np.exp(-net(torch.from_numpy(probe.astype(np.float32))).numpy().ravel())
        )
    got = BallnessScorer.load(path).confidences(probe.astype(np.float32))
    if not np.allclose(want, got, atol=1e-4):
        raise RuntimeError(f"{path}: cv2.dnn disagrees with torch ({got} against {want})")


def train_command(config: TrainConfig) -> int:
    t0 = time.monotonic()
    images = collect(config.data, config.cache)
    if config.robocup_only:
        images = [i for i in images if is_robocup_day(i.group)]
    blobs = sum(len(i.labels) for i in images)
    print(f"{len(images)} images, {blobs} blobs ({time.monotonic() - t0:.0f} s)")
    frames = list(robocup_frames(config.data / "robocup_ml"))
    check_robocup_order(frames, images, config.cache)
    choices: list[Choice] = []  # the small-ball pass's, each image under its fold's network

    def on_fold(fold: Fold) -> None:
        choices.extend(small_choices(fold.net, frames, images, fold.test_groups))

    pasted_from = frames if config.pasted > 0 else []
    per_group, thresholds, held_out = cross_validate(images, config, pasted_from, on_fold)
    print(format_counts(per_group))
    print("RoboCup, out of fold, at one threshold for every fold:")
    print(format_curve(images, held_out))
    robocup = {g: c for g, c in per_group.items() if is_robocup_day(g)}
    videos = {g: c for g, c in per_group.items() if not is_robocup_day(g)}
    # The shipped network's threshold: calibrated on every training day's out-of-fold
    # confidences (each image scored by a network that never saw its day).
    threshold = calibrate(images, held_out)
    # ... and a lost track's, on the blobs of each day's ball colour (`ballness_reacquire`)
    of_colour = of_ball_colour(images, held_out, AcdConfig())
    reacquire = calibrate(*of_colour)
    # ... and the small-ball pass's, on the same images' choices (`ballness_small`)
    small = calibrated(choices, threshold, FALSE_WEIGHT)
    everything = with_pasted(images, pasted_from, config, config.seed + 100)
    net = train_ensemble(everything, config, config.seed)
    total = sum(robocup.values(), Counts())
    report = {
        "trained_on": sorted({i.group for i in images}),
        "cross_day": {g: c.__dict__ for g, c in per_group.items()},
        "cross_day_robocup": total.__dict__,
        "cross_day_videos": {g: c.__dict__ for g, c in videos.items()},
        "fold_thresholds": thresholds,
        "pasted": config.pasted,
        "cross_day_at_shipped_threshold": by_source(images, held_out, threshold),
        "cross_day_of_ball_colour_at_reacquire_threshold": by_source(*of_colour, reacquire),
        "cross_day_small_ball_pass": small_pass_report(choices, threshold, small),
        "licence": "trained on robocup_ml (Apache-2.0, Andre Pool) and ball2.mp4 (MIT, "
        "Florian Trautweiler); see ballness.LICENCE",
    }
    background = AcdConfig().background
    meta = BallnessMeta(PATCH_SIZE, CONTEXT, threshold, background, reacquire, as_written(small))
    export(net, config.out, meta, report)
    print(f"at the shipped threshold, across days: {report['cross_day_at_shipped_threshold']}")
    at_reacquire = report["cross_day_of_ball_colour_at_reacquire_threshold"]
    print(f"of the ball's colour, at the reacquire threshold: {at_reacquire}")
    print(f"RoboCup, the small-ball pass at its threshold: {report['cross_day_small_ball_pass']}")
    told = "none, no pass" if meta.small_threshold is None else f"{small:.2f}"
    print(
        f"wrote {config.out} (threshold {threshold:.2f}, reacquire {reacquire:.2f}, small {told})"
        f" in {time.monotonic() - t0:.0f} s"
    )
    return 0
