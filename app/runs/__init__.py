"""The runs: one asyncio loop, each pipeline's run on it, and the wiring of each from the CLI's
options."""
