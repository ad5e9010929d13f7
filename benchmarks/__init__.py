"""Benchmarks of crane-gym (run as modules, e.g. ``python -m benchmarks.throughput``)."""
