"""Writing the evaluation's results: `results.json` (every number) and `results.md` (tables)."""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from pathlib import Path

from tracklens.app.eval.suites import Suite


def table(header: Sequence[str], rows: Sequence[Sequence[object]]) -> str:
    """A Markdown table."""
    lines = ["| " + " | ".join(header) + " |", "|" + " --- |" * len(header)]
    lines += ["| " + " | ".join(_cell(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def _cell(value: object) -> str:
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return "-" if math.isnan(value) else f"{value:.3g}"
    return str(value)


def json_ready(value: object) -> object:
    """NaN and infinities become null (JSON has none); tuples become lists."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {str(k): json_ready(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_ready(v) for v in value]
    return value


def write_json(path: Path, results: dict) -> Path:
    path.write_text(json.dumps(json_ready(results), indent=1, allow_nan=False) + "\n")
    return path


def acd_markdown(section: dict, hues: Sequence[int], distances: Sequence[float]) -> str:
    s = section["summary"]
    lights = list(s["default"]["correct_by_light"])
    head = ["mode", "interval correct", "chosen blob on the ball", *[f"light {x}" for x in lights]]
    rows = [
        [
            mode,
            f"{v['correct']}/{v['stills']}",
            f"{v['on_ball']}/{v['stills']}",
            *[f"{v['correct_by_light'][x]}" for x in lights],
        ]
        for mode, v in s.items()
    ]
    per_hue = []
    for hue in hues:
        cells = []
        for d in distances:
            group = [r for r in section["stills"] if r["hue"] == hue and r["distance_m"] == d]
            dflt = sum(r["default"]["correct"] for r in group)
            lit = sum(r["literal"]["correct"] for r in group)
            cells.append(f"{dflt}/{len(group)} · {lit}/{len(group)}")
        per_hue.append([hue, *cells])
    return (
        table(head, rows)
        + "\n\nPer hue and distance, lights correct (default · literal):\n\n"
        + table(["hue", *[f"{d:g} m" for d in distances]], per_hue)
    )


def table1_markdown(section: dict) -> str:
    rows = [
        [r["colour"], r["hue"], r["light"], r["start_m"], r["end_m"], f"{r['tracked_share']:.0%}"]
        for r in section["rows"]
    ]
    head = ["colour", "hue", "light", "start (m)", "end (m)", "frames tracked"]
    return table(head, rows) + "\n\nThe paper: red 2.0-6.2 m, yellow 2.0-4.1 m."


def experiments_markdown(section: dict) -> str:
    rows = []
    for name, e in section.items():
        if name == "paper":
            continue
        reacq = [r["reacquired_after_s"] for r in e["reacquisitions"]]
        rows.append(
            [
                name,
                e["frames"],
                e["tracked_share"],
                e["innovation"]["mean_cm"],
                e["innovation"]["variance_cm2"],
                e["nis"]["mean"],
                e["nis"]["share_in_band"],
                e["nis"]["consistent"],
                e["position_rmse_cm"],
                ", ".join("never" if r is None else f"{r:.2f} s" for r in reacq) or "-",
            ]
        )
    head = [
        "run",
        "frames",
        "tracked",
        "innovation mean (cm)",
        "variance (cm²)",
        "NIS mean (2 if consistent)",
        "NIS in 95 % band",
        "NIS consistent",
        "position RMSE (cm)",
        "reacquired after hiding",
    ]
    return (
        table(head, rows)
        + "\n\nThe paper (experiment 3): innovation mean ~3 cm, variance ~7 cm². Innovation is"
        " |z - H x-bar| of the updates used; reacquisition is the time from the ball's first"
        " visible frame after a hidden stretch to the first tracked frame."
    )


def follow_markdown(section: dict) -> str:
    rows = [
        [
            r["scenario"],
            r["frames"],
            r["min_clearance_m"],
            r["collisions"],
            f"{r['in_view_share']:.1%}",
            f"{r['detected_share']:.1%}",
            r["distance_error_mean_m"],
            r["distance_error_rms_m"],
        ]
        for r in section["rows"]
    ]
    head = [
        "scenario",
        "frames",
        "min clearance (m)",
        "collision frames",
        "target in view",
        "target detected",
        "distance error mean (m)",
        "distance error RMS (m)",
    ]
    follow_m = section["rows"][0]["follow_m"] if section["rows"] else math.nan
    return (
        table(head, rows)
        + f"\n\nDistance error: true target distance minus the following distance ({follow_m} m)"
        " over the frames the follower is following or avoiding."
    )


def write_markdown(path: Path, results: dict, suite: Suite, command: str) -> Path:
    parts = [
        f"# tracklens evaluation, suite `{suite.name}`",
        f"Regenerate: `{command}`",
        "## ACD: hue interval per ball hue, distance and light",
        acd_markdown(results["acd"], suite.acd_hues, suite.acd_distances_m),
        "## Table I analogue: range of continuous tracking",
        table1_markdown(results["table1"]),
        "## Experiments 1-3 analogues (red ball)",
        experiments_markdown(results["experiments"]),
        "## The follower's scenarios",
        follow_markdown(results["follow"]),
    ]
    path.write_text("\n\n".join(parts) + "\n")
    return path
