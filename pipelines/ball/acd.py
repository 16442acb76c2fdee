"""Automatic colour detection (ACD), paper 1 section III-A and its figure 1.

Two modes share one pass over the frame (blur, one HSV conversion, one foreground mask, the hue
quantised once through a lookup table; each hue window is then a second lookup on that quantised
image, and windows without enough pixels are skipped):

- ``"literal"``: the paper. 5x5 blur at full resolution; the named background colours removed;
  18 disjoint windows of 10 hues with fixed S and V bounds; external contours per window; contours
  under ``min_area_px`` dropped; the least relative error ``|pi r^2 - A| / A`` between the contour
  area A and its minimum enclosing circle (radius r) wins.
- ``"default"``: the same sweep, with the selection fixed where the real images showed it fails
  (``/work/shared/data/robocup_ml``, see ``tests/test_real_data.py``):
  * overlapping windows of 20 hues every 5 (36 windows, wrapping through 180 for reds), so a ball
    whose shading spreads its hue over more than 10 (the RoboCup ball: 10-90 % spread up to 14) is
    whole in some window instead of cut in two;
  * the blob's *pixel* area (holes subtracted, pixel-edge corrected) instead of the contour's
    polygon area: a ring (halo round a lamp) or a plate with a digit cut out is not a disk;
  * roundness = fill ratio A / (pi r^2) times solidity (A / convex hull area);
  * evidence: a blob of a dozen pixels is round whatever it is, so roundness is shrunk towards an
    uninformative prior by a pseudo-area, ``(A q + A0 q0) / (A + A0)``;
  * with a camera and the ball radius, the ball's expected image radius at that pixel from the
    ground-plane geometry (`PinholeCamera.ball_axes_px`): a log-normal factor on r / r_expected;
  * colour contrast: the ball is a compact colour region unlike its surroundings, while most
    false blobs are patches of a larger surface or dark pixels whose hue is noise. The factor
    ``min(1, c / contrast_ref)``, c the mean over a ring round the blob (out to its enclosing
    circle grown by half its radius) of each ring pixel's 8-bit Lab distance to the blob's mean
    colour;
  * the chosen interval is refined to the chosen blob's own hues (``AcdResult.refined``).
  It works on an image downscaled by ``work_scale`` (area averaging, then a 3x3 blur) for speed.
  The contrast costs a few array operations a blob, so blobs are scored by shape first and given
  their contrast in decreasing order of that shape score (an upper bound, the factor being at
  most 1) until no unscored blob can beat the best scored one: the winner is the same as with
  every blob scored (up to ``max_scored`` distinct blobs scored, a bound on the time), and
  only scored blobs are kept in ``AcdResult.candidates``.

Measured on the 75 RoboCup images (``tests/test_real_data.py``; tuned on the even-indexed ones,
checked on the odd ones and on ACD run on each of ball2.mp4's 24 labelled frames): contrast takes
the default from 25 to about 49 chosen in the ball box (literal: 12). Tried and not kept: the
distance between the blob's and the ring's *mean* colours (a grey mean of a mixed ring hid the
ball2 ball: 0/24 there), a chroma factor ``S V / 255`` (nothing on top of contrast on the RoboCup
images; it fails ball2's pale ball), agreement of the same blob across overlapping windows (-1),
edge support of the outline (+1 at most), a circle fitted to the outline off the image border
for balls cut by it (-1 to -5: it raises false picks more).

`consensus` is a helper for agreement over several frames: the pipeline (or a test) runs ACD on a
few frames and keeps the interval most of them agree on.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import cv2
import numpy as np

from pipelines.ball.background import foreground_mask
from pipelines.ball.ground_plane import PinholeCamera

HUE_MAX = 180  # OpenCV's 8-bit hue runs 0..179


@dataclass(frozen=True)
class HueInterval:
    """An inclusive OpenCV hue interval; lo > hi wraps through 180 (reds)."""

    lo: int
    hi: int

    def contains(self, hue: float) -> bool:
        h = hue % HUE_MAX
        return self.lo <= h <= self.hi if self.lo <= self.hi else (h >= self.lo or h <= self.hi)

    @property
    def centre(self) -> float:
        width = (self.hi - self.lo) % HUE_MAX
        return (self.lo + width / 2.0) % HUE_MAX

    def __str__(self) -> str:
        return f"{self.lo}-{self.hi}"


@dataclass(frozen=True)
class Candidate:
    """One contour of one hue interval, scored against its minimum enclosing circle."""

    interval: HueInterval
    contour: np.ndarray  # (N, 2) int32 pixel coordinates
    centre: tuple[float, float]  # enclosing circle centre (u, v), px
    radius: float  # enclosing circle radius, px
    area: float  # contour area, px^2
    relative_error: float  # the paper's |pi r^2 - A| / A
    score: float  # the mode's ranking score, lower is better (literal: relative_error)
    # Added (default mode's cues; nan / None in literal mode):
    pixel_area: float = math.nan  # pixels of the blob, holes subtracted, px^2
    fill_ratio: float = math.nan  # pixel_area / (pi (r + 1/2)^2), 1 for a disk
    solidity: float = math.nan  # pixel_area / convex hull pixel area
    expected_radius_px: float | None = None  # prior's semi-major axis there (with a camera)
    chroma: float = math.nan  # mean S V / 255 of the blob's pixels (work image)
    contrast: float = math.nan  # Lab distance between the blob's mean colour and its ring's
    colour_factor: float = math.nan  # min(1, contrast / contrast_ref) (x the chroma factor)
    holes: tuple[np.ndarray, ...] = field(default=(), repr=False)  # outlines of its holes


@dataclass(frozen=True)
class AcdResult:
    mode: str  # "literal" or "default"
    intervals: tuple[HueInterval, ...]  # the intervals swept, in order
    interval_scores: np.ndarray  # best score per interval, inf where no candidate survived
    candidates: tuple[Candidate, ...]  # every surviving candidate of the sweep
    chosen: Candidate | None  # the winner, None when nothing survived
    foreground: np.ndarray = field(repr=False)  # uint8 0/1, pixels left after background removal
    # Added: the chosen blob's own hue range (default mode), which `interval` then returns.
    refined: HueInterval | None = None

    @property
    def interval(self) -> HueInterval | None:
        """The interval the ODM should threshold on: the refined one when there is one."""
        if self.refined is not None:
            return self.refined
        return None if self.chosen is None else self.chosen.interval


MODES = ("default", "literal")


@dataclass(frozen=True)
class AcdConfig:
    """Settings of the sweep. ``None`` means "the mode's own value" (see `resolved`)."""

    mode: str = "default"  # "default" (improved) or "literal" (the paper, kept for comparison)
    background: tuple[str, ...] = ("green", "white")  # removed before the sweep (background.py)
    s_min: int = 60  # the fixed S and V bounds of every window (paper: "constant")
    v_min: int = 50
    s_max: int = 255
    v_max: int = 255
    blur_ksize: int = 5  # Gaussian blur at full resolution (scaled with work_scale)
    min_area_px: float = 12.0  # blobs under this many full-resolution px^2 are noise
    window: int | None = None  # hue window width: literal 10 (the paper), default 20
    step: int | None = None  # a window starts every `step` hues: literal 10, default 5
    work_scale: float | None = None  # the sweep's image scale: literal 1.0, default 0.5
    # Default mode only:
    evidence_area_px: float = 50.0  # A0: pseudo-area of the roundness prior (full-res px^2)
    prior_roundness: float = 0.4  # q0: roundness assumed for a blob too small to tell
    radius_log_sigma: float = 0.4  # spread of ln(r / r_expected) (about x1.5) with a camera
    radius_floor: float = 0.05  # the geometric factor never drops below this
    refine_interval: bool = True  # narrow the chosen window to the blob's own hues
    refine_quantiles: tuple[float, float] = (0.05, 0.95)
    refine_margin: int = 4  # hues added either side of the quantiles (shading and tint move them)
    refine_min_width: int = 10
    max_candidates: int = 64  # default mode keeps only this many best in `candidates`
    open_ksize: int = 0  # default mode: opening of the foreground mask, full-res px (0: none;
    # on the RoboCup images a 3x3 opening cost 6 of 25 hits and saved no time)
    colour_evidence: bool = True  # default mode: the chroma and contrast factors
    contrast_ref: float = 160.0  # 8-bit Lab distance to the ring at and above which it is 1
    chroma_ref: float = 0.0  # mean S V / 255 at and above which a chroma factor is 1 (0: none;
    # it helped on the RoboCup images only with a weaker contrast measure, and failed ball2)
    colour_power: float = 1.0  # the colour factor is raised to this (its weight against shape)
    max_scored: int = 256  # at most this many distinct blobs get their contrast (time bound)
    ring_frac: float = 0.5  # ring width, a fraction of the blob's radius (at least 2 work px)

    def resolved(self) -> tuple[int, int, float]:
        """(window, step, work_scale) for this mode."""
        if self.mode not in MODES:
            raise ValueError(f"unknown ACD mode {self.mode!r} (one of {', '.join(MODES)})")
        literal = self.mode == "literal"
        window = self.window if self.window is not None else (10 if literal else 20)
        step = self.step if self.step is not None else (10 if literal else 5)
        scale = self.work_scale if self.work_scale is not None else (1.0 if literal else 0.5)
        quantum = math.gcd(window, step)
        if not 0 < window <= HUE_MAX or HUE_MAX % quantum or not 0.0 < scale <= 1.0:
            raise ValueError(f"bad sweep: window {window}, step {step}, scale {scale}")
        return window, step, scale


def hue_distance(a: float, b: float) -> float:
    """Circular distance between two OpenCV hues."""
    d = abs(a - b) % HUE_MAX
    return min(d, HUE_MAX - d)


def hue_windows(width: int, step: int) -> tuple[HueInterval, ...]:
    """Windows of `width` hues starting every `step`; the last ones wrap through 180."""
    return tuple(HueInterval(lo, (lo + width - 1) % HUE_MAX) for lo in range(0, HUE_MAX, step))


@dataclass(frozen=True)
class _Sweep:
    """Lookup tables of one (window, step): hue -> bin, and per window bin -> 255 if inside."""

    intervals: tuple[HueInterval, ...]
    hue_lut: np.ndarray  # 256 -> bin index (255 for hues above 179)
    window_luts: tuple[np.ndarray, ...]
    window_bins: tuple[np.ndarray, ...]


_SWEEPS: dict[tuple[int, int], _Sweep] = {}


def _sweep(width: int, step: int) -> _Sweep:
    key = (width, step)
    if key not in _SWEEPS:
        quantum = math.gcd(width, step)
        n_bins = HUE_MAX // quantum
        hue_lut = np.full(256, 255, np.uint8)
        hue_lut[:HUE_MAX] = np.arange(HUE_MAX) // quantum
        intervals = hue_windows(width, step)
        luts, bins = [], []
        for iv in intervals:
            b = (np.arange(width // quantum) + iv.lo // quantum) % n_bins
            lut = np.zeros(256, np.uint8)
            lut[b] = 255
            luts.append(lut)
            bins.append(b)
        _SWEEPS[key] = _Sweep(intervals, hue_lut, tuple(luts), tuple(bins))
    return _SWEEPS[key]


def blurred_hsv(image_bgr: np.ndarray, blur_ksize: int, scale: float = 1.0) -> np.ndarray:
    """The paper's "blurred to remove noise" then HSV; downscaled by area averaging first."""
    return _blurred(image_bgr, blur_ksize, scale)[1]


def _blurred(image_bgr: np.ndarray, blur_ksize: int, scale: float) -> tuple[np.ndarray, np.ndarray]:
    """(blurred work-scale BGR, its HSV)."""
    img = image_bgr
    k = blur_ksize
    if scale != 1.0:
        h, w = image_bgr.shape[:2]
        size = (max(1, round(w * scale)), max(1, round(h * scale)))
        img = cv2.resize(image_bgr, size, interpolation=cv2.INTER_AREA)
        k = max(1, round(blur_ksize * scale)) | 1
    if k > 1:
        img = cv2.GaussianBlur(img, (k, k), 0)
    return img, cv2.cvtColor(img, cv2.COLOR_BGR2HSV)


def detect_colour(
    image_bgr: np.ndarray,
    config: AcdConfig,
    camera: PinholeCamera | None = None,
    ball_radius_m: float | None = None,
) -> AcdResult:
    """Sweep the hue circle and return the interval of the most ball-like blob.

    `camera` (whose intrinsics refer to this image's pixels) and `ball_radius_m` add the
    ground-plane size prior in default mode; literal mode ignores them.
    """
    window, step, scale = config.resolved()
    literal = config.mode == "literal"
    sweep = _sweep(window, step)
    work_bgr, hsv = _blurred(image_bgr, config.blur_ksize, scale)
    fg = foreground_mask(
        hsv, config.background, config.s_min, config.v_min, config.s_max, config.v_max
    )
    k_open = max(1, round(config.open_ksize * scale)) if config.open_ksize > 0 else 0
    if not literal and k_open > 1:  # speckle makes most of the contours: remove it once
        kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (k_open, k_open))
        fg = cv2.morphologyEx(fg, cv2.MORPH_OPEN, kernel)
    bins = cv2.LUT(cv2.extractChannel(hsv, 0), sweep.hue_lut)
    cv2.bitwise_or(bins, cv2.bitwise_not(fg), dst=bins)  # background -> bin 255
    hist = cv2.calcHist([bins], [0], None, [256], [0, 256]).ravel()
    min_area_work = config.min_area_px * scale * scale
    use_prior = camera is not None and ball_radius_m is not None and not literal

    scores = np.full(len(sweep.intervals), np.inf)
    candidates: list[Candidate] = []
    seen: dict[tuple[int, ...], int] = {}
    alias: dict[int, int] = {}  # window -> the earlier window with the same mask
    for i, (iv, lut, wbins) in enumerate(
        zip(sweep.intervals, sweep.window_luts, sweep.window_bins, strict=True)
    ):
        if hist[wbins].sum() < min_area_work:
            continue
        # Overlapping windows whose occupied bins are the same give the same mask: reuse it.
        occupied = tuple(int(b) for b in wbins if hist[b] > 0)
        if occupied in seen:
            scores[i] = scores[seen[occupied]]
            alias[i] = seen[occupied]
            continue
        seen[occupied] = i
        mask = cv2.LUT(bins, lut)
        if literal:
            found = _literal_candidates(mask, iv, config.min_area_px, scale)
        else:
            found = _default_candidates(
                mask, iv, config, scale, camera if use_prior else None, ball_radius_m
            )
        if found:
            scores[i] = min(c.score for c in found)
            candidates.extend(found)

    if not literal:
        if config.colour_evidence and candidates:
            candidates = _colour_scored(candidates, work_bgr, hsv, scale, config)
            # A window's best is now its best colour-scored blob; a window none of whose blobs
            # needed scoring keeps its shape score, a lower bound.
            index = {iv: i for i, iv in enumerate(sweep.intervals)}
            rescored: dict[int, float] = {}
            for c in candidates:
                i = index[c.interval]
                rescored[i] = min(rescored.get(i, math.inf), c.score)
            for i, sc in rescored.items():
                scores[i] = sc
            for i, j in alias.items():
                scores[i] = scores[j]
        candidates = sorted(candidates, key=lambda c: c.score)[: config.max_candidates]
    if scale != 1.0:  # contours were kept at the work scale: convert the survivors only
        candidates = [
            replace(
                c,
                contour=_to_full(c.contour, scale),
                holes=tuple(_to_full(h, scale) for h in c.holes),
            )
            for c in candidates
        ]
    chosen = min(candidates, key=lambda c: c.score) if candidates else None
    refined = None
    if chosen is not None and not literal and config.refine_interval:
        refined = _refine(hsv, fg, chosen, config, scale)
    fg01 = cv2.threshold(fg, 0, 1, cv2.THRESH_BINARY)[1]
    if scale != 1.0:
        fg01 = cv2.resize(
            fg01, (image_bgr.shape[1], image_bgr.shape[0]), interpolation=cv2.INTER_NEAREST
        )
    return AcdResult(
        mode=config.mode,
        intervals=sweep.intervals,
        interval_scores=scores,
        candidates=tuple(candidates),
        chosen=chosen,
        foreground=fg01,
        refined=refined,
    )


def _to_full(contour: np.ndarray, scale: float) -> np.ndarray:
    pts = contour.reshape(-1, 2)
    if scale == 1.0:
        return pts.astype(np.int32)
    return np.rint((pts + 0.5) / scale - 0.5).astype(np.int32)


def _literal_candidates(
    mask: np.ndarray, iv: HueInterval, min_area: float, scale: float
) -> list[Candidate]:
    """The paper: external contours, small ones dropped, |pi r^2 - A| / A."""
    contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    out = []
    s2 = scale * scale
    for c in contours:
        area = cv2.contourArea(c) / s2
        if area < min_area or area <= 0.0:
            continue
        (x, y), r = cv2.minEnclosingCircle(c)
        x, y, r = (x + 0.5) / scale - 0.5, (y + 0.5) / scale - 0.5, r / scale
        rel = abs(math.pi * r * r - area) / area
        out.append(Candidate(iv, c.reshape(-1, 2), (x, y), r, area, rel, rel))
    return out


def blob_roundness(
    contour: np.ndarray, holes: Sequence[np.ndarray] = ()
) -> tuple[float, float, float, tuple[float, float], float]:
    """(pixel area, fill ratio, solidity, circle centre, circle radius) of one blob.

    `contour` is a CHAIN_APPROX_NONE outline (its points are the boundary pixels) and `holes`
    the outlines of its holes. Pick's theorem turns polygon areas into pixel counts: the blob
    has A + B/2 + 1 pixels, a hole A - B/2 + 1, where B is the outline's pixel count. The
    enclosing circle's radius is taken to the pixels' outer edge (+1/2), so a digital disk has a
    fill ratio near 1 at any size instead of the polygon's bias against small blobs.
    """
    pix = cv2.contourArea(contour) + len(contour) / 2.0 + 1.0
    for h in holes:
        pix -= max(0.0, cv2.contourArea(h) - len(h) / 2.0 + 1.0)
    pix = max(pix, 1.0)
    (x, y), r = cv2.minEnclosingCircle(contour)
    fill = min(1.0, pix / (math.pi * (r + 0.5) ** 2))
    hull = cv2.convexHull(contour)
    hull_pix = cv2.contourArea(hull) + cv2.arcLength(hull, True) / 2.0 + 1.0
    solidity = min(1.0, pix / hull_pix)
    return pix, fill, solidity, (x, y), r


def _default_candidates(
    mask: np.ndarray,
    iv: HueInterval,
    config: AcdConfig,
    scale: float,
    camera: PinholeCamera | None,
    ball_radius_m: float | None,
) -> list[Candidate]:
    contours, hierarchy = cv2.findContours(mask, cv2.RETR_CCOMP, cv2.CHAIN_APPROX_NONE)
    if hierarchy is None:
        return []
    hier = hierarchy[0]
    holes: dict[int, list[np.ndarray]] = {}
    for k, h in enumerate(hier):
        if h[3] >= 0:
            holes.setdefault(int(h[3]), []).append(contours[k])
    s2 = scale * scale
    min_work = config.min_area_px * s2
    a0, q0 = config.evidence_area_px, config.prior_roundness
    out = []
    for k, c in enumerate(contours):
        if hier[k][3] >= 0:
            continue
        # Quick reject before the hull: the pixel count can only shrink by the holes.
        if len(c) < 4 or cv2.contourArea(c) + len(c) / 2.0 + 1.0 < min_work:
            continue
        pix, fill, solidity, (x, y), r = blob_roundness(c, holes.get(k, ()))
        if pix < min_work:
            continue
        area = pix / s2
        u, v = (x + 0.5) / scale - 0.5, (y + 0.5) / scale - 0.5
        radius = (r + 0.5) / scale  # to the outer edge of the pixels
        poly_area = cv2.contourArea(c) / s2
        rel = abs(math.pi * radius * radius - poly_area) / poly_area if poly_area > 0 else math.inf
        roundness = fill * solidity
        evidence = (area * roundness + a0 * q0) / (area + a0)
        expected = None
        factor = 1.0
        if camera is not None and ball_radius_m is not None:
            axes = camera.ball_axes_px(u, v, ball_radius_m)
            # The enclosing circle of the ball's ellipse has its semi-major axis as radius.
            expected = None if axes is None else axes[0]
            if expected is None or expected <= 0.0:
                factor = config.radius_floor
            else:
                z = math.log(radius / expected) / config.radius_log_sigma
                factor = max(config.radius_floor, math.exp(-0.5 * z * z))
        score = 1.0 - evidence * factor
        out.append(
            Candidate(
                iv,
                c.reshape(-1, 2),
                (u, v),
                radius,
                area,
                rel,
                score,
                pixel_area=area,
                fill_ratio=fill,
                solidity=solidity,
                expected_radius_px=expected,
                holes=tuple(h.reshape(-1, 2) for h in holes.get(k, ())),
            )
        )
    return out


def _blob_colour(
    c: Candidate,
    work_bgr: np.ndarray,
    hsv: np.ndarray,
    scale: float,
    ring_frac: float,
    with_chroma: bool,
) -> tuple[float, float]:
    """(mean chroma S V / 255 or nan without `with_chroma`, contrast) of one blob, on the work
    image.

    The contrast is the mean, over the ring's pixels, of their (8-bit) Lab distance to the blob's
    mean colour: unlike the distance between the two means it stays large when the surroundings
    are of several colours (a ball held in a hand against a wall, whose mean is a grey).

    The blob's pixels are its filled outline minus its holes (those of its window's mask); the
    ring is every pixel outside the filled outline and inside the blob's enclosing circle grown
    by max(2, ring_frac r). Means of a large blob are taken on every k-th row and column.
    """
    pts = c.contour  # still at the work scale here
    r = c.radius * scale  # enclosing radius to the pixels' outer edge, work px
    d = max(2.0, ring_frac * r)
    cu, cv_ = (c.centre[0] + 0.5) * scale - 0.5, (c.centre[1] + 0.5) * scale - 0.5
    hgt, wid = hsv.shape[:2]
    x0, y0 = max(0, math.floor(cu - r - d)), max(0, math.floor(cv_ - r - d))
    x1, y1 = min(wid, math.ceil(cu + r + d) + 1), min(hgt, math.ceil(cv_ + r + d) + 1)
    off = np.array([x0, y0], np.int32)
    filled = np.zeros((y1 - y0, x1 - x0), np.uint8)
    cv2.drawContours(filled, [pts - off], -1, 255, -1)
    blob = filled.copy() if c.holes else filled
    for hole in c.holes:
        cv2.drawContours(blob, [hole - off], -1, 0, -1)
        cv2.drawContours(blob, [hole - off], -1, 255, 1)  # a hole's outline is blob pixels
    ring = np.zeros_like(filled)
    cv2.circle(ring, (round(cu) - x0, round(cv_) - y0), round(r + d), 255, -1)
    cv2.subtract(ring, filled, dst=ring)
    k = max(1, round(r / 8))  # about 16 samples across
    if k > 1:
        blob, ring = np.ascontiguousarray(blob[::k, ::k]), np.ascontiguousarray(ring[::k, ::k])
        bgr = np.ascontiguousarray(work_bgr[y0:y1:k, x0:x1:k])
        sv = hsv[y0:y1:k, x0:x1:k]
    else:
        bgr, sv = work_bgr[y0:y1, x0:x1], hsv[y0:y1, x0:x1]
    if not blob.any():
        return 0.0, 0.0
    chroma = math.nan
    if with_chroma:
        s_ch = np.ascontiguousarray(sv[:, :, 1])
        chroma_img = cv2.multiply(s_ch, np.ascontiguousarray(sv[:, :, 2]), scale=1.0 / 255.0)
        chroma = cv2.mean(chroma_img, mask=blob)[0]
    if not ring.any():
        return chroma, 0.0
    lab = cv2.cvtColor(bgr, cv2.COLOR_BGR2LAB)
    mb = np.array(cv2.mean(lab, mask=blob)[:3], np.float32)
    diff = lab[ring > 0].astype(np.float32) - mb
    return chroma, float(np.sqrt((diff * diff).sum(axis=1)).mean())


def _colour_scored(
    candidates: list[Candidate],
    work_bgr: np.ndarray,
    hsv: np.ndarray,
    scale: float,
    config: AcdConfig,
) -> list[Candidate]:
    """The candidates that could win, with the colour factors in their scores.

    A candidate's shape score ``1 - e`` (e: roundness evidence times the size factor) bounds its
    final ``1 - e f`` from below, f <= 1, so candidates are scored best shape first until the
    next one's shape score is no better than the best final score so far, or `max_scored`
    distinct blobs have been scored (a bound on the time; the blobs left out are worse by shape
    than all those scored).
    """
    out: list[Candidate] = []
    cache: dict[tuple[int, ...], tuple[float, float]] = {}
    best = math.inf
    for c in sorted(candidates, key=lambda c: c.score):
        if c.score >= best or len(cache) >= config.max_scored:
            break
        x, y, w, h = cv2.boundingRect(c.contour)
        key = (x, y, w, h, len(c.contour), round(c.pixel_area))
        if key not in cache:  # overlapping windows often trace the same blob
            cache[key] = _blob_colour(
                c, work_bgr, hsv, scale, config.ring_frac, config.chroma_ref > 0.0
            )
        chroma, contrast = cache[key]
        factor = min(1.0, contrast / config.contrast_ref)
        if config.chroma_ref > 0.0:
            factor *= min(1.0, chroma / config.chroma_ref)
        factor **= config.colour_power
        score = 1.0 - (1.0 - c.score) * factor
        out.append(replace(c, score=score, chroma=chroma, contrast=contrast, colour_factor=factor))
        best = min(best, score)
    return out


def _refine(
    hsv: np.ndarray, fg: np.ndarray, chosen: Candidate, config: AcdConfig, scale: float
) -> HueInterval:
    """The chosen window re-centred on, and narrowed to, the quantiles of the blob's own hues.

    The blob was traced in one window, so a ball whose hue sits near that window's edge has
    pixels just outside it: hues up to one window-width from the window's centre count, so the
    refined interval may leave the window to centre on the ball.
    """
    iv = chosen.interval
    width = (iv.hi - iv.lo) % HUE_MAX + 1
    base = iv.lo + width // 2
    pts = np.rint((chosen.contour.astype(np.float64) + 0.5) * scale - 0.5).astype(np.int32)
    x, y, w, h = cv2.boundingRect(pts)
    blob = np.zeros((h, w), np.uint8)
    cv2.drawContours(blob, [pts - np.array([x, y], np.int32)], -1, 255, -1)
    cv2.bitwise_and(blob, fg[y : y + h, x : x + w], dst=blob)
    hues = hsv[y : y + h, x : x + w, 0][blob > 0].astype(np.int32)
    rel = (hues - base + HUE_MAX // 2) % HUE_MAX - HUE_MAX // 2  # signed offset from the centre
    rel = rel[np.abs(rel) <= width]
    if rel.size == 0:
        return iv
    q_lo, q_hi = np.quantile(rel, config.refine_quantiles)
    lo = math.floor(q_lo) - config.refine_margin
    hi = math.ceil(q_hi) + config.refine_margin
    # Between refine_min_width and the window's own width, about the blob's median hue.
    target = min(max(hi - lo + 1, config.refine_min_width), width)
    if target != hi - lo + 1:
        lo = round(float(np.median(rel)) - (target - 1) / 2)
        hi = lo + target - 1
    return HueInterval((base + lo) % HUE_MAX, (base + hi) % HUE_MAX)


def consensus(
    results: Sequence[AcdResult], *, min_votes: int = 2, tolerance: float = 10.0
) -> HueInterval | None:
    """Agreement over several frames: the interval whose centre most others lie within
    `tolerance` hues of (ties: the earliest), or None with fewer than `min_votes` in agreement."""
    found = [r.interval for r in results if r.interval is not None]
    best, best_votes = None, 0
    for a in found:
        votes = sum(hue_distance(a.centre, b.centre) <= tolerance for b in found)
        if votes > best_votes:
            best, best_votes = a, votes
    return best if best_votes >= min_votes else None
