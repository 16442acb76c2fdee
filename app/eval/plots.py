"""The evaluation's plots: PNG files (matplotlib, Agg) and the same series in one `.rrd`.

Experiments 1-3 are drawn like the paper's figures 5-7: the estimated and true distance over
time, the innovation over time (and for experiment 2 the bearing and its angular innovation),
with the stretches where the ball was hidden shaded.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import rerun as rr
from tracklens.app.eval import metrics
from tracklens.app.eval.ball_runs import BallRunRecord
from tracklens.app.eval.follow_runs import FollowRunRecord


def _shade_hidden(ax, rec: BallRunRecord) -> None:
    for r in metrics.reacquisitions(rec.t_s, rec.visible, rec.tracking):
        ax.axvspan(r.hidden_from_s, r.hidden_to_s, color="0.85", label="ball hidden")


def bearing_series(rec: BallRunRecord) -> dict[str, np.ndarray]:
    """Bearings (deg) of the estimate and the truth, and the angular innovation (deg)."""
    measured = rec.predicted_xy + rec.innovation_xy
    angular = metrics.angle_difference(
        np.arctan2(measured[:, 1], measured[:, 0]),
        np.arctan2(rec.predicted_xy[:, 1], rec.predicted_xy[:, 0]),
    )
    return {
        "estimate": np.degrees(np.arctan2(rec.estimate_xy[:, 1], rec.estimate_xy[:, 0])),
        "truth": np.degrees(np.arctan2(rec.truth_xy[:, 1], rec.truth_xy[:, 0])),
        "angular_innovation": np.degrees(angular),
    }


def experiment_figure(name: str, rec: BallRunRecord, path: Path) -> Path:
    with_bearing = name == "exp2"
    fig, axes = plt.subplots(3 if with_bearing else 2, 1, figsize=(8, 7), sharex=True)
    ax = axes[0]
    _shade_hidden(ax, rec)
    ax.plot(rec.t_s, np.hypot(*rec.truth_xy.T), "k--", lw=1, label="truth")
    ax.plot(rec.t_s, np.hypot(*rec.estimate_xy.T), "C0", label="estimate")
    ax.set_ylabel("distance to the ball (m)")
    _dedup_legend(ax)
    ax = axes[1]
    _shade_hidden(ax, rec)
    ax.plot(rec.t_s, 100 * np.hypot(*rec.innovation_xy.T), "C3", lw=1)
    ax.set_ylabel("innovation |y| (cm)")
    if with_bearing:
        b = bearing_series(rec)
        ax = axes[2]
        _shade_hidden(ax, rec)
        ax.plot(rec.t_s, b["truth"], "k--", lw=1, label="bearing, truth")
        ax.plot(rec.t_s, b["estimate"], "C0", label="bearing, estimate")
        ax.plot(rec.t_s, b["angular_innovation"], "C3", lw=1, label="angular innovation")
        ax.set_ylabel("degrees")
        _dedup_legend(ax)
    axes[-1].set_xlabel("time (s)")
    fig.suptitle(f"{name}: the tracker against the simulator's truth")
    return _save(fig, path)


def table1_figure(rows: list[dict], path: Path) -> Path:
    fig, ax = plt.subplots(figsize=(8, 0.35 * len(rows) + 1.5))
    for k, r in enumerate(rows):
        if r["start_m"] is not None:
            ax.plot([r["start_m"], r["end_m"]], [k, k], lw=6, solid_capstyle="butt", color="C0")
    ax.set_yticks(range(len(rows)), [f"{r['colour']} x{r['light']}" for r in rows])
    ax.invert_yaxis()
    ax.set_xlabel("distance tracked continuously (m)")
    ax.set_title("Table I analogue: range run per colour and light level")
    return _save(fig, path)


def acd_figure(section: dict, hues: tuple, distances: tuple, path: Path) -> Path:
    """Share of light levels at which the default ACD's interval holds the hue."""
    grid = np.zeros((len(hues), len(distances)))
    counts = np.zeros_like(grid)
    for s in section["stills"]:
        i, j = hues.index(s["hue"]), distances.index(s["distance_m"])
        grid[i, j] += s["default"]["correct"]
        counts[i, j] += 1
    fig, ax = plt.subplots(figsize=(6, 0.3 * len(hues) + 1.5))
    im = ax.imshow(grid / np.maximum(counts, 1), vmin=0, vmax=1, cmap="viridis", aspect="auto")
    ax.set_xticks(range(len(distances)), [f"{d:g}" for d in distances])
    ax.set_yticks(range(len(hues)), [str(h) for h in hues])
    ax.set_xlabel("distance (m)")
    ax.set_ylabel("ball hue (OpenCV)")
    ax.set_title("ACD default: interval correct (share of light levels)")
    fig.colorbar(im, ax=ax)
    return _save(fig, path)


def follow_figure(name: str, rec: FollowRunRecord, path: Path) -> Path:
    fig, axes = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
    axes[0].plot(rec.t_s, rec.distance_m, "C0", label="target distance (truth)")
    axes[0].axhline(rec.follow_distance_m, color="k", ls="--", lw=1, label="following distance")
    axes[0].set_ylabel("m")
    axes[0].legend(loc="upper right")
    axes[1].plot(rec.t_s, rec.clearance_m, "C2", label="clearance (truth)")
    axes[1].axhline(0.4, color="C3", ls="--", lw=1, label="safety distance")
    axes[1].set_ylabel("m")
    axes[1].set_xlabel("time (s)")
    axes[1].legend(loc="upper right")
    fig.suptitle(f"follower, {name}")
    return _save(fig, path)


def _dedup_legend(ax) -> None:
    handles, labels = ax.get_legend_handles_labels()
    unique = dict(zip(labels, handles, strict=True))
    ax.legend(unique.values(), unique.keys(), loc="upper right", fontsize=8)


def _save(fig, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def write_rrd(
    path: Path,
    pngs: list[Path],
    experiments: dict[str, BallRunRecord],
    follows: dict[str, FollowRunRecord],
) -> Path:
    """The plots as images, and the runs' series as scalars over a `time` timeline."""
    rec = rr.RecordingStream("tracklens_eval")
    rec.save(path)
    for png in pngs:
        rec.log(f"eval/plots/{png.stem}", rr.EncodedImage(path=png), static=True)
    for name, run in experiments.items():
        series = {
            "distance/estimate": np.hypot(*run.estimate_xy.T),
            "distance/truth": np.hypot(*run.truth_xy.T),
            "innovation_cm": 100 * np.hypot(*run.innovation_xy.T),
            "nis": run.nis,
        }
        if name == "exp2":
            series |= {f"bearing_deg/{k}": v for k, v in bearing_series(run).items()}
        _log_series(rec, f"eval/{name}", run.t_s, series)
    for name, follow in follows.items():
        series = {"distance_m": follow.distance_m, "clearance_m": follow.clearance_m}
        _log_series(rec, f"eval/follow/{name}", follow.t_s, series)
    rec.flush()
    rec.disconnect()
    return path


def _log_series(rec, base: str, t_s: np.ndarray, series: dict[str, np.ndarray]) -> None:
    for key, values in series.items():
        ok = np.isfinite(values)
        if ok.any():
            rec.send_columns(
                f"{base}/{key}",
                indexes=[rr.TimeColumn("time", duration=t_s[ok])],
                columns=rr.Scalars.columns(scalars=values[ok]),
            )
