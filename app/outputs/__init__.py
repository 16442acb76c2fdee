"""Where a run's results go: the Rerun sink and its viewers, and the CSV writers."""
