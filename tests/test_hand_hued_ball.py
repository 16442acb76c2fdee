"""A ball of nearly the hand's hue (`refine.without_surround`): ball2's green ball turned yellow
(hue 25; the hand is 6-16), its refined interval taken about the labelled ball as a search
that chose it would. Real data: skipped where ../shared/data is absent."""

from __future__ import annotations

import csv

import cv2
import numpy as np
from tracklens.app.eval.ballness_data import Circle
from tracklens.pipelines.ball.acd import AcdConfig, HueInterval
from tracklens.pipelines.ball.acd.masks import window_tables, work_frame
from tracklens.pipelines.ball.acd.refine import RING, circle_pixels, refined_interval
from tracklens.pipelines.ball.acd.result import Candidate

from bench.darkened_video import recoloured

YELLOW = -20  # hues: ball2's ball (45) turned to 25


def test_a_yellow_ball_s_interval_leaves_out_the_hand_round_it(shared_data) -> None:
    """On every 20th labelled frame, the interval holds most of the ball and almost none of
    the hand's pixels round it. Without leaving out the hues commoner round the ball than on
    it, frames 40, 140, 200, 600 and 620 take 38-54 % of the pixels round the ball."""
    video = shared_data("ball_videos/ball2.mp4")
    labels = shared_data("ball_videos/ball2.labels.csv")
    with labels.open() as f:
        balls = {
            int(row["frame"]): Circle(float(row["u"]), float(row["v"]), float(row["radius_px"]))
            for row in csv.DictReader(f)
            if row["visible"] == "1" and int(row["frame"]) % 20 == 0
        }
    config = AcdConfig()
    window, step, scale = config.resolved()
    tables = window_tables(window, step)
    capture = cv2.VideoCapture(str(video))
    round_shares, ball_shares = [], []
    frame = 0
    while frame <= max(balls):
        ok, image = capture.read()
        assert ok, f"{video}: frame {frame} unreadable"
        ball = balls.get(frame)
        frame += 1
        if ball is None:
            continue
        work = work_frame(recoloured(image, ball, YELLOW, 1.0), config, tables, scale)
        chosen = Candidate(
            HueInterval(15, 34), np.zeros((1, 2), np.int32), (ball.u, ball.v), ball.r, 0, 0, 0
        )
        interval = refined_interval(work.hsv, work.foreground, chosen, config, scale)
        on = circle_pixels(work.hsv, work.foreground, chosen, scale)[:, 0]
        around = circle_pixels(work.hsv, work.foreground, chosen, scale, RING)[:, 0]
        ball_shares.append(interval.contains_array(on).mean())
        round_shares.append(interval.contains_array(around).mean())
    capture.release()
    assert len(round_shares) >= 40
    assert max(round_shares) < 0.06
    assert min(ball_shares) > 0.7 and float(np.median(ball_shares)) > 0.85
