"""Baseline ball detectors for the benchmark: what the paper's pipeline is measured against."""
