"""HSI, region growing and motion (pipelines/follow) on hand-made images."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
from tracklens.pipelines.follow.hsi import bgr_to_hsi_exact, hue_distance_deg, to_hsi
from tracklens.pipelines.follow.motion import MotionConfig, MotionDetector, learn_colour
from tracklens.pipelines.follow.region_growing import (
    ColourModel,
    GrowConfig,
    find_seed_pixel,
    grow_region,
)
from tracklens.pipelines.follow.result import Seed

from tests.colours import hsi_to_bgr

# --- HSI ------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("bgr", "hue", "intensity"),
    [
        ((0, 0, 255), 0.0, 85.0),  # red
        ((0, 255, 0), 120.0, 85.0),  # green
        ((255, 0, 0), 240.0, 85.0),  # blue
        ((0, 255, 255), 60.0, 170.0),  # yellow
        ((255, 0, 255), 300.0, 170.0),  # magenta
        ((60, 120, 180), 30.0, 120.0),  # R 180 G 120 B 60: theta = acos(1) ... = 30
    ],
)
def test_hsi_hand_computed(bgr, hue, intensity):
    img = np.full((4, 4, 3), bgr, np.uint8)
    h, _, i = bgr_to_hsi_exact(img)
    assert h[0, 0] == pytest.approx(hue, abs=1e-6)
    assert i[0, 0] == pytest.approx(intensity)
    fast = to_hsi(img)
    assert hue_distance_deg(float(fast.hue_deg[0, 0]), hue) <= 2.0
    assert abs(int(fast.intensity[0, 0]) - intensity) <= 0.5


def test_fast_hue_matches_hsi_over_the_cube():
    grid = np.stack(np.meshgrid(*[np.arange(0, 256, 5)] * 3), -1).reshape(-1, 1, 3)
    grid = grid.astype(np.uint8)
    h, s, i = bgr_to_hsi_exact(grid)
    fast = to_hsi(grid)
    chromatic = s > 0.1
    assert hue_distance_deg(h, fast.hue_deg)[chromatic].max() <= 2.3
    assert np.abs(fast.intensity.astype(float) - i).max() <= 0.5


def test_hue_wraps():
    assert hue_distance_deg(355.0, 5.0) == pytest.approx(10.0)
    assert hue_distance_deg(0.0, 180.0) == pytest.approx(180.0)
    # R 255, B 30: just below 360, i.e. near red from the magenta side
    h, _, _ = bgr_to_hsi_exact(np.array([[[30, 0, 255]]], np.uint8))
    assert 350.0 < h[0, 0] < 360.0
    assert (
        hue_distance_deg(float(to_hsi(np.array([[[30, 0, 255]]], np.uint8)).hue_deg[0, 0]), 0) < 10
    )


# --- region growing -------------------------------------------------------------------------


GREY = (110, 110, 110)
CFG = GrowConfig()


def scene(*blobs, shape=(240, 320)):
    img = np.full((*shape, 3), GREY, np.uint8)
    for (x, y, w, h), colour in blobs:
        img[y : y + h, x : x + w] = colour
    return img


def test_blob_grows_exactly():
    shirt = hsi_to_bgr(325, 0.5, 135)
    img = scene(((100, 60, 80, 90), shirt))
    model = ColourModel.from_ranges((310, 340), (125, 145))
    assert model.seed == Seed(325.0, 135.0)
    hsi = to_hsi(img)
    seed_px = find_seed_pixel(hsi, model, CFG.min_saturation)
    region = grow_region(hsi, seed_px, model, CFG)
    truth = np.zeros((240, 320), bool)
    truth[60:150, 100:180] = True
    assert np.array_equal(region.mask, truth)
    assert region.pixels == 80 * 90
    assert region.centroid == pytest.approx((139.5, 104.5))


def test_close_but_outside_neighbour_does_not_merge():
    shirt = hsi_to_bgr(325, 0.5, 135)
    near_hue = hsi_to_bgr(325 + 26, 0.5, 135)  # 26 degrees away: outside +-20
    near_int = hsi_to_bgr(325, 0.5, 135 + 25)  # 25 grey levels brighter
    inside = hsi_to_bgr(325 + 15, 0.5, 135 - 15)  # within +-20 of both: merges
    img = scene(
        ((100, 60, 80, 90), shirt),
        ((180, 60, 40, 90), near_hue),
        ((100, 150, 80, 40), near_int),
        ((60, 60, 40, 90), inside),
    )
    hsi = to_hsi(img)
    model = ColourModel.from_ranges((310, 340), (125, 145))
    region = grow_region(hsi, (140, 100), model, CFG)
    truth = np.zeros((240, 320), bool)
    truth[60:150, 60:180] = True
    assert np.array_equal(region.mask, truth)


def test_hue_wrap_region():
    red_a = hsi_to_bgr(352, 0.6, 100)
    red_b = hsi_to_bgr(8, 0.6, 100)  # 16 degrees from red_a across 0/360
    img = scene(((50, 50, 40, 40), red_a), ((90, 50, 40, 40), red_b))
    hsi = to_hsi(img)
    model = ColourModel.from_ranges((350, 10), (90, 110))
    assert model.seed.hue_deg == pytest.approx(0.0)
    region = grow_region(hsi, (60, 60), model, CFG)
    assert region.pixels == 80 * 40


def test_same_colour_not_connected_is_excluded():
    shirt = hsi_to_bgr(200, 0.6, 120)
    img = scene(((40, 40, 60, 60), shirt), ((200, 100, 50, 50), shirt))
    hsi = to_hsi(img)
    model = ColourModel.from_ranges((190, 210), (110, 130))
    # near the second blob's last centroid: the seed is taken there, the first blob stays out
    seed_px = find_seed_pixel(hsi, model, CFG.min_saturation, near=(230, 120))
    region = grow_region(hsi, seed_px, model, CFG)
    assert region.pixels == 50 * 50
    assert region.centroid == pytest.approx((224.5, 124.5))
    # no last centroid: the largest patch wins
    seed_px = find_seed_pixel(hsi, model, CFG.min_saturation)
    assert grow_region(hsi, seed_px, model, CFG).pixels == 60 * 60


def test_lone_noise_pixel_is_no_seed_and_grey_never_merges():
    red = hsi_to_bgr(0, 0.7, 90)
    img = scene(((10, 10, 1, 1), red))
    hsi = to_hsi(img)
    model = ColourModel.from_ranges((350, 10), (80, 100))
    assert find_seed_pixel(hsi, model, CFG.min_saturation) is None
    # a red blob on grey of its intensity: grey has no hue, it must not merge
    img = np.full((100, 100, 3), (90, 90, 90), np.uint8)
    img[30:60, 30:60] = red
    hsi = to_hsi(img)
    assert grow_region(hsi, (40, 40), model, CFG).pixels == 900
    literal = GrowConfig(min_saturation=0)
    assert grow_region(hsi, (40, 40), model, literal).pixels == 100 * 100


def test_seed_outside_window_gives_none():
    img = scene(((100, 60, 80, 90), hsi_to_bgr(100, 0.5, 135)))
    model = ColourModel.from_ranges((310, 340), (125, 145))
    assert grow_region(to_hsi(img), (140, 100), model, CFG) is None


# --- motion ---------------------------------------------------------------------------------


def textured(rng, shape=(240, 320)):
    base = rng.integers(60, 160, (shape[0] // 8, shape[1] // 8, 3), dtype=np.uint8)
    img = cv2.resize(base, (shape[1], shape[0]), interpolation=cv2.INTER_NEAREST)
    return cv2.cvtColor(cv2.cvtColor(img, cv2.COLOR_BGR2GRAY), cv2.COLOR_GRAY2BGR)


def feed(det, frames):
    out = None
    for stamp, img in frames:
        out = det.step(stamp, to_hsi(img).intensity)
    return out


def test_moved_blob_gives_motion_and_its_colour():
    rng = np.random.default_rng(1)
    bg = textured(rng)
    shirt = hsi_to_bgr(140, 0.6, 110)
    a, b = bg.copy(), bg.copy()
    a[80:180, 60:130] = shirt
    b[80:180, 100:170] = shirt  # moved 40 px right in 0.3 s
    det = MotionDetector(MotionConfig())
    assert det.step(0, to_hsi(a).intensity) is None  # nothing 0.3 s old yet
    res = det.step(300_000_000, to_hsi(b).intensity)
    assert res.moving and res.fraction >= 0.02
    x, y, w, h = res.roi
    assert x <= 60 and x + w >= 170 and y <= 80 and y + h >= 180
    learned = learn_colour(to_hsi(b), res.roi, MotionConfig(), GrowConfig())
    assert hue_distance_deg(learned.seed.hue_deg, 140) <= 4
    assert abs(learned.seed.intensity - 110) <= 3
    u, v = learned.seed_px
    assert 100 < u < 169 and 80 < v < 179  # inside the shirt where it is now


def test_of_two_colours_in_the_mover_the_larger_region_is_learned():
    """Trousers fill most of the region of interest, but the shirt is the larger region."""
    rng = np.random.default_rng(4)
    img = textured(rng)
    img[20:120, 60:200] = hsi_to_bgr(350, 0.7, 70)  # shirt: 100 x 140
    img[120:230, 100:160] = hsi_to_bgr(218, 0.6, 60)  # trousers: 110 x 60
    roi = (90, 90, 80, 140)  # the legs moved: the box holds mostly trousers (2400 vs 6600 px)
    learned = learn_colour(to_hsi(img), roi, MotionConfig(), GrowConfig())
    assert hue_distance_deg(learned.seed.hue_deg, 350) <= 4
    only_legs = learn_colour(to_hsi(img), (100, 125, 60, 100), MotionConfig(), GrowConfig())
    assert hue_distance_deg(only_legs.seed.hue_deg, 218) <= 4  # one colour: that one


def test_static_scene_and_noise_give_no_motion():
    rng = np.random.default_rng(2)
    bg = textured(rng)
    det = MotionDetector(MotionConfig())
    feed(det, [(0, bg)])
    res = det.step(300_000_000, to_hsi(bg).intensity)
    assert not res.moving and res.fraction == 0.0
    noisy = [
        np.clip(bg.astype(np.int16) + rng.normal(0, 8, bg.shape), 0, 255).astype(np.uint8)
        for _ in range(2)
    ]
    det = MotionDetector(MotionConfig())
    det.step(0, to_hsi(noisy[0]).intensity)
    res = det.step(300_000_000, to_hsi(noisy[1]).intensity)
    assert res.fraction < 0.02 and not res.moving


def test_reference_is_the_frame_0_3_s_before():
    bg = np.full((60, 80, 3), 100, np.uint8)
    moved = bg.copy()
    moved[10:40, 10:40] = 200
    det = MotionDetector(MotionConfig())
    frames = [(k * 50_000_000, bg if k < 7 else moved) for k in range(8)]
    stamps = [det.step(s, to_hsi(f).intensity) for s, f in frames]
    assert all(r is None for r in stamps[:6])  # under 0.3 s of history
    assert stamps[6].reference_stamp_ns == 0 and not stamps[6].moving
    assert stamps[7].reference_stamp_ns == 50_000_000 and stamps[7].moving
    # a stream gap longer than max_interval_s gives no verdict
    assert det.step(2_000_000_000, to_hsi(bg).intensity) is None
