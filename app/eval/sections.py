"""The evaluation's sections, each a plain dict (JSON-ready) plus, for the runs over time, the
per-frame records the plots are drawn from."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import asdict
from typing import TypedDict

import numpy as np
from tracklens.app.eval import metrics
from tracklens.app.eval.ball_runs import BallRunRecord, run_ball
from tracklens.app.eval.follow_runs import FollowRunRecord, run_follow
from tracklens.app.eval.suites import COLOURS, Suite
from tracklens.app.sources.conversions import pinhole_from_sim
from tracklens.drivers.sim import BALL_RADIUS_M, DEFAULT_CAMERA, render_still
from tracklens.pipelines.ball.acd import AcdConfig, detect_colour

Tick = Callable[[str], None]
ACD_MODES = {"default": AcdConfig(), "literal": AcdConfig(mode="literal")}


class _AcdJudgement(TypedDict):
    """One ACD mode on one still."""

    interval: str | None
    correct: bool
    on_ball: bool


def acd_section(suite: Suite, tick: Tick) -> dict:
    """ACD on simulator stills: is the interval it returns the ball's hue, and is its chosen blob
    on the ball, per hue x distance x light, for the default and the paper-literal mode."""
    camera = pinhole_from_sim(DEFAULT_CAMERA)
    stills: list[dict[str, object]] = []
    judged: list[tuple[float, dict[str, _AcdJudgement]]] = []  # each still's light, its modes
    for hue in suite.acd_hues:
        for distance in suite.acd_distances_m:
            for light in suite.lights:
                tick(f"ACD hue {hue} at {distance} m, light {light}")
                frame = render_still(distance, 0.0, ball_hue=hue, light=light, seed=suite.seed)
                modes: dict[str, _AcdJudgement] = {}
                for mode, config in ACD_MODES.items():
                    res = detect_colour(frame.image, config, camera, BALL_RADIUS_M)
                    iv = res.interval
                    on_ball = res.chosen is not None and math.hypot(
                        res.chosen.centre[0] - frame.truth.u, res.chosen.centre[1] - frame.truth.v
                    ) <= max(frame.truth.radius_px, 2.0)
                    modes[mode] = {
                        "interval": None if iv is None else str(iv),
                        "correct": iv is not None and iv.contains(hue),
                        "on_ball": bool(on_ball),
                    }
                stills.append({"hue": hue, "distance_m": distance, "light": light, **modes})
                judged.append((light, modes))
    summary = {}
    for mode in ACD_MODES:
        summary[mode] = {
            "correct": sum(m[mode]["correct"] for _, m in judged),
            "on_ball": sum(m[mode]["on_ball"] for _, m in judged),
            "stills": len(stills),
            "correct_by_light": {
                str(light): sum(m[mode]["correct"] for lit, m in judged if lit == light)
                for light in suite.lights
            },
        }
    return {"stills": stills, "summary": summary}


def table1_section(suite: Suite, tick: Tick) -> dict:
    """The Table I analogue: the `range` run per colour and light; a frame counts as tracked when
    the tracker is in `tracking` within 10 % of the distance (at least 0.1 m) of the truth; the
    first and last true distance of the longest tracked stretch (gaps of 5 frames bridged)."""
    rows = []
    for name in suite.table1_colours:
        for light in suite.lights:
            tick(f"Table I: {name} ball, light {light}")
            rec = run_ball(
                "range",
                hue=COLOURS[name],
                light=light,
                seed=suite.seed,
                duration_s=suite.table1_duration_s,
            )
            distance = np.hypot(*rec.truth_xy.T)
            ok = rec.tracking & metrics.tracked_within(rec.estimate_xy, rec.truth_xy)
            stretch = metrics.longest_stretch(ok)
            rows.append(
                {
                    "colour": name,
                    "hue": COLOURS[name],
                    "light": light,
                    "start_m": None if stretch is None else round(float(distance[stretch[0]]), 2),
                    "end_m": None if stretch is None else round(float(distance[stretch[1]]), 2),
                    "tracked_share": round(float(ok.mean()), 3),
                    "frames": len(ok),
                }
            )
    return {"rows": rows, "paper": {"red": [2.0, 6.2], "yellow": [2.0, 4.1]}}


def experiment_summary(rec: BallRunRecord) -> dict:
    """Innovation, NIS consistency, reacquisition and estimation error of one run."""
    used = ~np.isnan(rec.nis)
    innovation = metrics.innovation_stats(rec.innovation_xy[used])
    nis = metrics.nis_consistency(rec.nis[used])
    error = np.hypot(*(rec.estimate_xy - rec.truth_xy).T)
    error = error[rec.tracking]
    return {
        "frames": len(rec.t_s),
        "tracked_share": round(float(rec.tracking.mean()), 3) if len(rec.t_s) else None,
        "innovation": asdict(innovation),
        "nis": asdict(nis),
        "position_rmse_cm": float(100 * np.sqrt(np.mean(error**2))) if error.size else None,
        "reacquisitions": [
            asdict(r) for r in metrics.reacquisitions(rec.t_s, rec.visible, rec.tracking)
        ],
    }


def experiments_section(suite: Suite, tick: Tick) -> tuple[dict, dict[str, BallRunRecord]]:
    """Experiments 1-3 with the red ball: per-frame records and their summaries."""
    records, out = {}, {}
    for name in suite.experiments:
        tick(f"experiment {name}")
        rec = run_ball(name, hue=0, seed=suite.seed, duration_s=suite.experiment_duration_s)
        records[name] = rec
        out[name] = experiment_summary(rec)
    out["paper"] = {"exp3": {"innovation_mean_cm": 3.0, "innovation_variance_cm2": 7.0}}
    return out, records


def follow_section(suite: Suite, tick: Tick) -> tuple[dict, dict[str, FollowRunRecord]]:
    """The follower's scenarios, closed loop: clearance, collisions, view, following distance."""
    records, rows = {}, []
    for name in suite.follow_scenarios:
        tick(f"follower {name}")
        rec = run_follow(name, seed=suite.seed, duration_s=suite.follow_duration_s)
        records[name] = rec
        stats = metrics.follow_stats(
            rec.clearance_m,
            rec.collided,
            rec.visible,
            rec.detected,
            rec.distance_m,
            rec.following,
            rec.follow_distance_m,
        )
        rows.append({"scenario": name, **asdict(stats), "follow_m": rec.follow_distance_m})
    return {"rows": rows}, records
