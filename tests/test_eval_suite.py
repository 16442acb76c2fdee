"""`tracklens eval --suite tiny`: every section of the results filled, every output file written;
`tracklens bench` on a few frames."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from tracklens.app.cli import main
from tracklens.app.eval.stage_bench import RESOLUTIONS, run_bench
from tracklens.app.eval.suites import SUITES

from tests.rrd import Recording

pytestmark = pytest.mark.slow  # the evaluation suite's runs


@pytest.fixture(scope="module")
def tiny(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("eval")
    assert main(["eval", "--suite", "tiny", "--out", str(out)]) == 0
    return out


def test_every_section_is_filled(tiny):
    results = json.loads((tiny / "results.json").read_text())
    suite = SUITES["tiny"]
    acd = results["acd"]
    assert len(acd["stills"]) == len(suite.acd_hues) * len(suite.acd_distances_m)
    for mode in ("default", "literal"):
        assert acd["summary"][mode]["stills"] == len(acd["stills"])
        assert all(isinstance(s[mode]["correct"], bool) for s in acd["stills"])
    rows = results["table1"]["rows"]
    assert [r["colour"] for r in rows] == list(suite.table1_colours)
    assert all(r["start_m"] is not None and r["end_m"] > r["start_m"] for r in rows)
    for name in suite.experiments:
        e = results["experiments"][name]
        assert e["frames"] > 0 and e["innovation"]["samples"] > 0
        assert e["innovation"]["mean_cm"] >= 0 and e["nis"]["mean"] > 0
        assert e["position_rmse_cm"] is not None
    follow = results["follow"]["rows"]
    assert [r["scenario"] for r in follow] == list(suite.follow_scenarios)
    assert all(r["frames"] > 0 and r["min_clearance_m"] > 0 for r in follow)


def test_tables_plots_and_rrd_are_written(tiny):
    md = (tiny / "results.md").read_text()
    for heading in ("## ACD", "## Table I", "## Experiments 1-3", "## The follower"):
        assert heading in md
    assert "tracklens eval --suite tiny" in md
    results = json.loads((tiny / "results.json").read_text())
    pngs = [f for f in results["files"] if f.endswith(".png")]
    assert {"acd.png", "table1.png", "exp1.png", "exp2.png", "exp3.png"} <= set(pngs)
    for name in pngs:
        assert (tiny / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    rrd = Recording(tiny / "plots.rrd")
    entities = rrd.entities()
    assert "/eval/plots/exp1" in entities
    assert "/eval/exp2/bearing_deg/angular_innovation" in entities
    assert "/eval/exp3/innovation_cm" in entities and "time" in rrd.timelines()


def test_an_unknown_suite_is_a_user_error(tmp_path, capsys):
    assert main(["eval", "--suite", "huge", "--out", str(tmp_path)]) == 2
    assert "unknown suite 'huge'" in capsys.readouterr().err


def test_bench_times_every_row_at_both_resolutions_with_accuracy():
    result = run_bench(frames=8)
    assert result["frames"] == 8
    assert set(result["resolutions"]) == set(RESOLUTIONS)
    for res in result["resolutions"].values():
        for row, samples in res["times"].items():
            assert len(samples) > 0 and min(samples) >= 0 and np.median(samples) > 0, row
        assert len(res["times"]["ACD literal (paper)"]) == 8
        rate, false = res["accuracy"]["pipeline (ACD default + ODM + KF)"]
        assert rate == 1.0 and false == 0.0  # exp3 opens with the ball still and in view
    with pytest.raises(ValueError, match="--frames must be positive"):
        run_bench(frames=0)
