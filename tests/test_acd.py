"""The colour detector (ACD): hue intervals, background removal, both modes' selection rules,
and the acceptance sweep over ball hues, distances and light on simulator stills."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
from tracklens.pipelines.ball.acd import (
    AcdConfig,
    AcdResult,
    Candidate,
    HueInterval,
    consensus,
    detect_colour,
    hue_distance,
    hue_windows,
    same_colour,
)
from tracklens.pipelines.ball.acd.refine import refined_interval, without_surround
from tracklens.pipelines.ball.background import (
    BACKGROUND_COLOURS,
    background_mask,
    foreground_mask,
    remove_background,
)
from tracklens.pipelines.ball.ground_plane import PinholeCamera

SIM_CAMERA = PinholeCamera(640, 480, 320.0, 320.0, 320.0, 240.0, 0.80, 40.0)
BALL_RADIUS_M = 0.11


def bgr_of(hue: int, s: int = 230, v: int = 220) -> tuple[int, int, int]:
    px = cv2.cvtColor(np.uint8([[[hue, s, v]]]), cv2.COLOR_HSV2BGR)[0, 0]
    return int(px[0]), int(px[1]), int(px[2])


# --- HueInterval ------------------------------------------------------------------------------


def test_interval_plain() -> None:
    iv = HueInterval(20, 29)
    assert iv.contains(20) and iv.contains(29) and iv.contains(24.5)
    assert not iv.contains(19) and not iv.contains(30)
    assert iv.centre == pytest.approx(24.5)


def test_interval_wraps_through_180() -> None:
    iv = HueInterval(175, 4)
    for h in (175, 179, 0, 4, 180, 183):  # 180 and 183 are 0 and 3 again
        assert iv.contains(h), h
    for h in (5, 90, 174):
        assert not iv.contains(h), h
    assert iv.centre == pytest.approx(179.5)
    assert str(iv) == "175-4"


def test_hue_distance_is_circular() -> None:
    assert hue_distance(178, 2) == pytest.approx(4)
    assert hue_distance(2, 178) == pytest.approx(4)
    assert hue_distance(0, 90) == pytest.approx(90)


def test_same_colour_is_each_centre_within_the_other() -> None:
    assert same_colour(HueInterval(26, 45), HueInterval(28, 44))  # the ball's, refined again
    assert not same_colour(HueInterval(26, 45), HueInterval(6, 25))  # a hand's
    assert same_colour(HueInterval(175, 5), HueInterval(178, 8))  # through 180
    assert not same_colour(HueInterval(26, 45), None) and same_colour(None, None)


def test_literal_windows_are_the_papers_18() -> None:
    ws = hue_windows(10, 10)
    assert len(ws) == 18
    assert ws[0] == HueInterval(0, 9) and ws[-1] == HueInterval(170, 179)
    covered = [sum(w.contains(h) for w in ws) for h in range(180)]
    assert covered == [1] * 180


def test_default_windows_overlap_and_wrap() -> None:
    ws = hue_windows(20, 5)
    assert len(ws) == 36
    assert HueInterval(175, 14) in ws and HueInterval(165, 4) in ws
    covered = [sum(w.contains(h) for w in ws) for h in range(180)]
    assert covered == [4] * 180  # every hue lies in four windows, reds included


def test_mode_resolution_and_errors() -> None:
    assert AcdConfig(mode="literal").resolved() == (10, 10, 1.0)
    assert AcdConfig(mode="rules").resolved() == (20, 5, 0.5)
    with pytest.raises(ValueError, match="unknown ACD mode"):
        AcdConfig(mode="fancy").resolved()


# --- background removal -----------------------------------------------------------------------


def _patch_image() -> np.ndarray:
    """Four quadrants: field green, white, a saturated red, a saturated blue (BGR)."""
    img = np.zeros((40, 40, 3), np.uint8)
    img[:20, :20] = bgr_of(60, 165, 140)  # the simulator's carpet
    img[:20, 20:] = (230, 230, 230)
    img[20:, :20] = bgr_of(0)
    img[20:, 20:] = bgr_of(110)
    return img


def test_background_mask_removes_green_and_white_only() -> None:
    hsv = cv2.cvtColor(_patch_image(), cv2.COLOR_BGR2HSV)
    bg = background_mask(hsv, ("green", "white"))
    assert bg.dtype == np.uint8
    assert (bg[:20, :20] == 255).all() and (bg[:20, 20:] == 255).all()
    assert (bg[20:] == 0).all()
    only_white = background_mask(hsv, ("white",))
    assert (only_white[:20, :20] == 0).all() and (only_white[:20, 20:] == 255).all()


def test_foreground_mask_and_remove_background() -> None:
    hsv = cv2.cvtColor(_patch_image(), cv2.COLOR_BGR2HSV)
    fg = foreground_mask(hsv, ("green", "white"), s_min=60, v_min=50)
    assert (fg[:20] == 0).all() and (fg[20:] == 255).all()
    cleaned = remove_background(hsv, ("green",))
    assert (cleaned[:20, :20] == 0).all() and (cleaned[20:] == hsv[20:]).all()


def test_unknown_background_colour_is_named() -> None:
    hsv = np.zeros((4, 4, 3), np.uint8)
    with pytest.raises(KeyError, match="purple"):
        background_mask(hsv, ("purple",))
    assert {"green", "white"} <= set(BACKGROUND_COLOURS)


def test_green_band_spares_the_yellows() -> None:
    """The RoboCup ball's median hue is 28-44 and its field's 50-64: green starts at 45."""
    (box,) = BACKGROUND_COLOURS["green"]
    assert box.h_lo == 45 and box.h_lo > 44 and box.h_hi >= 70


# --- selection rules on hand-made images ------------------------------------------------------


def _shapes_image() -> np.ndarray:
    """On the field green: a red disk, a blue square, a yellow thin ellipse, a magenta triangle."""
    img = np.full((240, 320, 3), bgr_of(60, 165, 140), np.uint8)
    cv2.circle(img, (60, 60), 18, bgr_of(0), -1)
    cv2.rectangle(img, (150, 40), (190, 80), bgr_of(110), -1)
    cv2.ellipse(img, (250, 60), (30, 10), 0, 0, 360, bgr_of(25), -1)
    pts = np.array([[60, 150], [110, 220], [10, 220]], np.int32)
    cv2.fillPoly(img, [pts], bgr_of(150))
    return img


@pytest.mark.slow
@pytest.mark.parametrize("mode", ["literal", "rules"])
def test_roundest_contour_wins(mode: str) -> None:
    res = detect_colour(_shapes_image(), AcdConfig(mode=mode))
    assert res.chosen is not None
    assert res.interval is not None and res.interval.contains(0)
    u, v = res.chosen.centre
    assert abs(u - 60) < 2.0 and abs(v - 60) < 2.0
    assert res.chosen.radius == pytest.approx(18.5, abs=1.5)
    # Every shape was a candidate; the square is the runner-up under the paper's rule. (The
    # default keeps only the blobs it had to score for contrast: the shape-only rule keeps all.)
    cfg = (
        AcdConfig(mode=mode)
        if mode == "literal"
        else AcdConfig(mode="rules", colour_evidence=False)
    )
    shape_only = detect_colour(_shapes_image(), cfg)
    hues = {h for c in shape_only.candidates for h in (0, 110, 25, 150) if c.interval.contains(h)}
    assert hues == {0, 110, 25, 150}


def test_contrast_prefers_a_ball_unlike_its_surroundings() -> None:
    """Two equally round disks on the field: a dull olive one, close to the field's colour, and
    a smaller orange one. Shape alone cannot tell them apart (the bigger one wins on evidence);
    the contrast with a ring round each picks the orange one."""
    img = np.full((240, 320, 3), bgr_of(60, 165, 140), np.uint8)
    cv2.circle(img, (80, 120), 24, bgr_of(38, 120, 120), -1)
    cv2.circle(img, (230, 120), 16, bgr_of(12), -1)
    shape = detect_colour(img, AcdConfig(mode="rules", colour_evidence=False))
    assert shape.interval is not None and shape.interval.contains(38)
    res = detect_colour(img, AcdConfig(mode="rules"))
    assert res.interval is not None and res.interval.contains(12)
    c = res.chosen
    assert c is not None and abs(c.centre[0] - 230) < 2.0 and 0.0 < c.colour_factor <= 1.0
    assert c.contrast > 60.0
    assert all(c.score <= o.score and o.colour_factor == o.colour_factor for o in res.candidates)


def test_literal_scores_are_the_papers_relative_error() -> None:
    res = detect_colour(_shapes_image(), AcdConfig(mode="literal"))
    for c in res.candidates:
        assert c.score == c.relative_error
        assert c.relative_error == pytest.approx(abs(np.pi * c.radius**2 - c.area) / c.area)
    assert len(res.intervals) == 18 and res.interval_scores.shape == (18,)
    assert np.isfinite(res.interval_scores).sum() >= 4  # blurred edges add a few mixed hues
    assert res.foreground.dtype == np.uint8 and set(np.unique(res.foreground)) <= {0, 1}
    assert res.foreground.shape == (240, 320)


def test_default_sees_a_ring_is_not_a_disk() -> None:
    """A ring (a lamp's halo, a plate with its digit cut out) has a round outline: the
    paper's contour area counts its hole, the default's pixel area does not."""
    img = np.full((240, 320, 3), bgr_of(60, 165, 140), np.uint8)
    cv2.circle(img, (80, 120), 40, bgr_of(170), -1)
    cv2.circle(img, (80, 120), 26, (235, 235, 235), -1)  # white inside: removed as background
    cv2.circle(img, (230, 120), 12, bgr_of(100), -1)  # a smaller, slightly squashed disk
    cv2.ellipse(img, (230, 120), (12, 10), 0, 0, 360, bgr_of(100), -1)
    img[108:133, 218:243][np.hypot(*np.mgrid[-12:13, -12:13]) > 12.5] = bgr_of(60, 165, 140)
    literal = detect_colour(img, AcdConfig(mode="literal"))
    default = detect_colour(img, AcdConfig(mode="rules"))
    assert literal.interval is not None and literal.interval.contains(170)
    assert default.interval is not None and default.interval.contains(100)


def test_nothing_to_find() -> None:
    img = np.full((120, 160, 3), bgr_of(60, 165, 140), np.uint8)
    for mode in ("literal", "rules"):
        res = detect_colour(img, AcdConfig(mode=mode))
        assert res.chosen is None and res.interval is None and not res.candidates
        assert np.isinf(res.interval_scores).all()


def test_refined_interval_centres_on_the_blobs_hue() -> None:
    res = detect_colour(_shapes_image(), AcdConfig(mode="rules"))
    assert res.refined is not None and res.chosen is not None
    assert res.interval == res.refined
    width = (res.refined.hi - res.refined.lo) % 180 + 1
    assert 10 <= width <= 20
    assert res.refined.contains(0)
    # Within the refinement's margin of the disc's hue: its blurred rim, red blending into the
    # field's green, adds hues on one side only.
    assert hue_distance(res.refined.centre, 0.0) <= AcdConfig().refine_margin
    unrefined = detect_colour(_shapes_image(), AcdConfig(mode="rules", refine_interval=False))
    assert unrefined.refined is None and unrefined.interval == unrefined.chosen.interval


def test_refined_interval_moves_onto_the_ball_from_a_crescent_of_it() -> None:
    """The blob a window traced can be the part of the ball inside it: the shaded lower rim
    (hue 36) of a ball of hue 45, traced in the window 20-39, the hand (hue 15) beside it. Its
    own hues would keep the interval at 20-39; the circle round it holds the rest of the ball."""
    hsv = np.zeros((120, 160, 3), np.uint8)
    hsv[..., 1:] = 200
    yy, xx = np.mgrid[:120, :160]
    r = np.hypot(xx - 80, yy - 60)
    rim = (r > 24) & (r <= 30) & (yy >= 60)
    hsv[..., 0][r <= 24] = 45  # the ball's lit face, outside the window
    hsv[..., 0][rim] = 36
    hsv[..., 0][(r > 30) & (r <= 36) & (xx > 95)] = 15  # the hand beside it
    contours, _ = cv2.findContours(rim.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    (u, v), radius = cv2.minEnclosingCircle(contours[0])
    crescent = Candidate(HueInterval(20, 39), contours[0].reshape(-1, 2), (u, v), radius, 0, 0, 0)
    fg = np.full((120, 160), 255, np.uint8)
    refined = refined_interval(hsv, fg, crescent, AcdConfig(), 1.0)
    assert refined.contains(45) and not refined.contains(15)
    assert hue_distance(refined.centre, 45) <= 5.0


def _ball_in_hand(hand_hue: int | None) -> tuple[np.ndarray, Candidate]:
    """A yellow ball (hue 20-30 across its face) with, where `hand_hue` is given, a hand of
    that hue (and one hue either side) all round it: the HSV image and the ball's blob."""
    hsv = np.zeros((120, 160, 3), np.uint8)
    hsv[..., 1:] = 200
    yy, xx = np.mgrid[:120, :160]
    r = np.hypot(xx - 80, yy - 60)
    hsv[..., 0] = np.where(r <= 25, 20 + np.clip((xx - 55) // 5, 0, 10), 0).astype(np.uint8)
    if hand_hue is not None:
        hand = (r > 25) & (r <= 55)
        hsv[..., 0][hand] = (hand_hue + (xx[hand] % 3) - 1).astype(np.uint8)
    contour = cv2.ellipse2Poly((80, 60), (25, 25), 0, 0, 360, 10)
    return hsv, Candidate(HueInterval(15, 34), contour, (80.0, 60.0), 25.0, 0, 0, 0)


def test_the_refined_interval_leaves_out_the_hand_s_hues_round_the_ball() -> None:
    """A ball of nearly the hand's hue: the interval about the ball reaches into the hand's
    hues (17-19); they are commoner round the ball than on it, so they are left out. Alone
    before the background (nothing round it), or with a hand of another hue, the ball keeps
    the interval that it had."""
    fg = np.full((120, 160), 255, np.uint8)
    config = AcdConfig()
    hsv, ball = _ball_in_hand(18)
    in_hand = refined_interval(hsv, fg, ball, config, 1.0)
    assert not any(in_hand.contains(h) for h in (17, 18, 19))
    assert all(in_hand.contains(h) for h in range(20, 31))
    hsv, ball = _ball_in_hand(None)
    alone_fg = np.where(hsv[..., 0] > 0, 255, 0).astype(np.uint8)  # the rest is background
    alone = refined_interval(hsv, alone_fg, ball, config, 1.0)
    assert alone.contains(17) and alone.contains(18)
    hsv, ball = _ball_in_hand(100)
    assert refined_interval(hsv, fg, ball, config, 1.0) == alone


def test_without_surround_trims_an_end_while_the_ring_holds_its_hue_more() -> None:
    ball = np.repeat(np.arange(20, 31), 100)
    ring = np.repeat(np.arange(14, 22), 200)  # a neighbour whose hues overlap the ball's edge
    trimmed = without_surround(HueInterval(15, 34), ball, ring, 10)
    assert (trimmed.lo, trimmed.hi) == (22, 34)  # 20 and 21: commoner in the ring
    narrow = without_surround(HueInterval(15, 34), ball, np.repeat(np.arange(15, 35), 100), 16)
    assert (narrow.hi - narrow.lo) % 180 + 1 == 16  # never under the minimum width
    assert without_surround(HueInterval(15, 34), ball, ring[:100], 10) == HueInterval(15, 34)


def test_consensus_over_frames() -> None:
    def result(iv: HueInterval | None) -> AcdResult:
        return AcdResult("rules", (), np.zeros(0), (), None, np.zeros((1, 1), np.uint8), iv)

    votes = [result(HueInterval(40, 52)), result(None), result(HueInterval(5, 14))]
    votes += [result(HueInterval(42, 55)), result(HueInterval(176, 8))]
    assert consensus(votes) == HueInterval(40, 52)
    assert consensus(votes[:3]) is None  # no two agree
    assert consensus(votes[:3], min_votes=1) == HueInterval(40, 52)
    # Agreement is circular: 176-8 and 5-14 are 7.5 hues apart through 180.
    assert consensus([votes[4], votes[2]]) == HueInterval(176, 8)


# --- the acceptance sweep on simulator stills -------------------------------------------------

# Fourteen hues round the circle, skipping the field's green band (the background colour "green"
# is H 45-85 and the carpet sits at 58): the paper assumes the ball's colour is not the ground's.
BALL_HUES = (0, 8, 16, 24, 32, 96, 104, 112, 120, 132, 144, 156, 168, 176)


@pytest.mark.parametrize("light", [1.0, 0.5], ids=["normal", "dim"])
@pytest.mark.parametrize("distance_m", [1.0, 3.0, 6.0])
@pytest.mark.parametrize("hue", BALL_HUES)
def test_default_finds_the_ball_hue(render, hue: int, distance_m: float, light: float) -> None:
    frame = render(distance_m, 0.0, ball_hue=hue, light=light, seed=hue)
    res = detect_colour(frame.image, AcdConfig(mode="rules"))
    assert res.interval is not None, "nothing survived the sweep"
    assert res.interval.contains(hue), f"chose {res.interval} for hue {hue}"
    assert res.chosen is not None
    u, v = res.chosen.centre
    t = frame.truth
    assert np.hypot(u - t.u, v - t.v) < max(2.0, 0.5 * t.radius_px)


@pytest.mark.parametrize("distance_m", [1.0, 3.0, 6.0])
def test_camera_prior_matches_the_ball(render, distance_m: float) -> None:
    frame = render(distance_m, 10.0, ball_hue=120, light=0.5)
    res = detect_colour(frame.image, AcdConfig(mode="rules"), SIM_CAMERA, BALL_RADIUS_M)
    assert res.chosen is not None and res.interval is not None and res.interval.contains(120)
    assert res.chosen.expected_radius_px == pytest.approx(frame.truth.radius_px, rel=0.15)
    assert res.chosen.radius == pytest.approx(frame.truth.radius_px, rel=0.2)


def test_literal_is_cut_by_its_window_edges(render) -> None:
    """The paper's disjoint windows split a ball whose hue straddles an edge; the default's
    overlapping windows do not. (A record of why the default differs, not a requirement.)"""
    misses = 0
    for hue in (8, 112, 120):
        frame = render(6.0, 0.0, ball_hue=hue)
        lit = detect_colour(frame.image, AcdConfig(mode="literal"))
        misses += lit.interval is None or not lit.interval.contains(hue)
        dflt = detect_colour(frame.image, AcdConfig(mode="rules"))
        assert dflt.interval is not None and dflt.interval.contains(hue)
    assert misses >= 1
