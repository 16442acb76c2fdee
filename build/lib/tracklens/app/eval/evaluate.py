"""`tracklens eval`: a suite's sections run, then results.json, results.md, PNGs and an .rrd."""

from __future__ import annotations

import sys
import time
from dataclasses import asdict
from pathlib import Path

import cv2
from tqdm import tqdm
from tracklens.app.eval import plots, report, sections
from tracklens.app.eval.suites import get_suite


def run_eval(suite_name: str, out_dir: Path) -> dict:
    """Run the suite, write its outputs into `out_dir`, return the results (as in the JSON)."""
    suite = get_suite(suite_name)
    out_dir.mkdir(parents=True, exist_ok=True)
    cv2.setNumThreads(1)  # 2 cores shared: one for the run, one for everything else
    bar = tqdm(total=suite.jobs(), file=sys.stderr, unit="run")
    started = [False]

    def tick(what: str) -> None:
        """Called as each job starts: the previous one is done."""
        if started[0]:
            bar.update()
        started[0] = True
        bar.set_description(what)

    t0 = time.perf_counter()
    try:
        acd = sections.acd_section(suite, tick)
        table1 = sections.table1_section(suite, tick)
        experiments, ball_records = sections.experiments_section(suite, tick)
        follow, follow_records = sections.follow_section(suite, tick)
        bar.update()
    finally:
        bar.close()
    results = {
        "suite": asdict(suite),
        "seconds": round(time.perf_counter() - t0, 1),
        "acd": acd,
        "table1": table1,
        "experiments": experiments,
        "follow": follow,
    }
    pngs = [
        plots.acd_figure(acd, suite.acd_hues, suite.acd_distances_m, out_dir / "acd.png"),
        plots.table1_figure(table1["rows"], out_dir / "table1.png"),
        *(plots.experiment_figure(n, r, out_dir / f"{n}.png") for n, r in ball_records.items()),
        *(
            plots.follow_figure(n, r, out_dir / f"follow_{n}.png")
            for n, r in follow_records.items()
        ),
    ]
    plots.write_rrd(out_dir / "plots.rrd", pngs, ball_records, follow_records)
    results["files"] = [p.name for p in pngs] + ["plots.rrd", "results.md"]
    report.write_json(out_dir / "results.json", results)
    command = f"tracklens eval --suite {suite.name} --out {out_dir}"
    report.write_markdown(out_dir / "results.md", results, suite, command)
    return results
