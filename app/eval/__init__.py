"""The evaluation: the papers' results reproduced on the simulator, real labelled images scored,
and the speed of each stage against baselines.

- `app.eval.evaluate.run_eval(suite, out_dir)`: `tracklens eval` (suites in `app.eval.suites`);
- `app.eval.images.score_folder(dir)`: `tracklens eval-images`;
- `app.eval.stage_bench.run_bench(frames)`: `tracklens bench`;
- `app.eval.metrics`: the pure metrics they share.
"""
