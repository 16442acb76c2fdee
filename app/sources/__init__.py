"""Where a run's messages come from: one module per source kind, and the conversions from the
drivers' messages to the pipelines' readings."""
