"""The `eval`, `eval-images` and `bench` subcommands: arguments in, files and tables out."""

from __future__ import annotations

import json
import sys
from dataclasses import asdict, replace
from pathlib import Path

from tracklens.app.errors import UserError
from tracklens.app.eval.report import json_ready


def _json(value: object, indent: int | None = None) -> str:
    """`value` as strict JSON: a rate of nothing (NaN) is null, as JSON readers expect."""
    return json.dumps(json_ready(value), indent=indent, allow_nan=False)


def eval_command(suite: str, out: Path) -> int:
    from tracklens.app.eval.evaluate import run_eval
    from tracklens.app.eval.suites import get_suite

    get_suite(suite)  # an unknown name fails before anything runs
    results = run_eval(suite, out)
    print((out / "results.md").read_text())
    print(f"tracklens: wrote {', '.join(results['files'])} and results.json in {out}")
    return 0


def eval_images_command(folder: Path, out: Path, rrd: bool = True) -> int:
    import cv2
    from tqdm import tqdm
    from tracklens.app.eval.image_views import contact_sheet, write_rrd
    from tracklens.app.eval.images import (
        MODES,
        find_labelled_images,
        format_table,
        outcome_line,
        score_folder,
    )

    cv2.setNumThreads(1)  # ms per image on one core, as on the robot
    images = find_labelled_images(folder)
    unlabelled = sum(i.labels is None for i in images)
    if unlabelled:
        print(
            f"tracklens: {unlabelled} image(s) without a label file, in sessions with labels,"
            " scored as images without a ball (YOLO's convention)",
            file=sys.stderr,
        )
    total = len(images) * len(MODES)
    # (disable=None: no bar where stderr is no terminal, a log file)
    with tqdm(total=total, file=sys.stderr, unit="image", disable=None) as bar:
        report, per_image = score_folder(folder, bar.update)
    print(format_table(report))
    out.mkdir(parents=True, exist_ok=True)
    path = out / "images.json"
    path.write_text(_json(report, indent=1) + "\n")
    lines = out / "images.jsonl"
    with lines.open("w") as f:
        for mode, results in per_image.items():
            for r in results:
                f.write(_json(outcome_line(mode, r)) + "\n")
    written = [path, lines]
    sheet = out / "misses.png"
    sheet.unlink(missing_ok=True)
    if contact_sheet(per_image["default"], sheet):
        written.append(sheet)
    recording = out / "images.rrd"
    recording.unlink(missing_ok=True)  # an earlier run's would be taken for this one's
    if rrd:
        write_rrd(per_image, recording)
        written.append(recording)
    print(f"tracklens: wrote {', '.join(str(p) for p in written)}")
    return 0


def eval_video_command(
    video: Path, labels: Path, camera_config: Path | None, config: Path | None, out: Path
) -> int:
    from tracklens.app.eval.video import colour_spans, eval_video, verdict_line
    from tracklens.app.eval.video_views import bad_streaks, contact_sheet

    if not video.is_file():
        raise UserError(f"{video}: no such video file")
    if not labels.is_file():
        raise UserError(f"{labels}: no such labels file")
    out.mkdir(parents=True, exist_ok=True)
    run = eval_video(video, labels, camera_config, config, out / "tracks.csv")
    if run.score.visible + run.score.hidden == 0:
        raise UserError(
            f"{labels}: none of the {run.score.unlabelled} frames of {video} is labelled"
            " (frames count from 0)"
        )
    print(f"{video.name}: {run.score.summary()}")
    spans = colour_spans(run.verdicts)
    print(f"tracklens: colours in use: {'; '.join(s.describe() for s in spans)}")
    path = out / "video.json"
    colours = {"colours": [asdict(s) for s in spans]}
    path.write_text(_json({"video": str(video), **run.score.as_dict(), **colours}, indent=1) + "\n")
    frames = out / "frames.jsonl"
    frames.write_text("".join(_json(verdict_line(v)) + "\n" for v in run.verdicts))
    written = [path, run.tracks, frames]
    sheet = out / "misses.png"
    sheet.unlink(missing_ok=True)  # an earlier run's would be taken for this one's
    streaks = bad_streaks(run.verdicts)
    shown = contact_sheet(video, streaks, run.turn_deg, sheet)
    if shown:
        written.append(sheet)
    print(f"tracklens: wrote {', '.join(str(p) for p in written)}")
    if shown:
        print(
            f"tracklens: {sheet.name} shows {shown} of the run's {len(streaks)} streaks of"
            " misses and false detections (consecutive frames), the longest, at their first frame"
        )
    return 0


def train_command(
    data: Path,
    out: Path | None,
    folds: int,
    epochs: int,
    robocup_only: bool = False,
    pasted: float = 1.0,
) -> int:
    try:
        import torch  # noqa: F401
    except ImportError:
        raise UserError(
            "training needs the train extra: make train, or"
            " .venv/bin/pip install -c constraints.txt -e '.[train]'"
        ) from None
    from tracklens.app.eval.ballness_train import TrainConfig
    from tracklens.app.eval.ballness_train import train_command as train

    if not (data / "robocup_ml").is_dir():
        raise UserError(
            f"{data}: no robocup_ml folder to train on (--data names the folder that holds"
            " robocup_ml/ and ball_videos/: ../shared/data beside the clone)"
        )
    if not pasted >= 0:
        raise UserError(f"--pasted {pasted}: expected a number of images, 0 or more")
    config = TrainConfig(data, folds=folds, epochs=epochs, robocup_only=robocup_only, pasted=pasted)
    return train(config if out is None else replace(config, out=out))


def bench_command(frames: int, scenario: str, out: Path | None) -> int:
    from tracklens.app.eval.stage_bench import format_bench, run_bench

    result = run_bench(frames, scenario)
    print(format_bench(result))
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        path = out / "bench.json"
        path.write_text(_json(_medians(result), indent=1) + "\n")
        print(f"tracklens: wrote {path}")
    return 0


def _medians(result: dict) -> dict:
    """The bench's JSON: median and p95 ms per row instead of every sample."""
    import numpy as np

    out = {k: v for k, v in result.items() if k != "resolutions"}
    out["resolutions"] = {
        name: {
            "ms": {
                row: {
                    "median": float(np.median(1e3 * np.asarray(s))),
                    "p95": float(np.percentile(1e3 * np.asarray(s), 95)),
                }
                for row, s in res["times"].items()
            },
            "accuracy": {
                row: {"hit_rate": rate, "false_per_frame": false}
                for row, (rate, false) in res["accuracy"].items()
            },
        }
        for name, res in result["resolutions"].items()
    }
    return out
