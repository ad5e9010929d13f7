"""Simulator throughput, every configuration measured side by side in one run:
``python -m benchmarks.throughput`` writes docs/PERFORMANCE.md. ``naive`` is the textbook
reference implementation, ``headline`` the self-contained timing loops of the scalar
and vector envs (also the child of ``--against``), ``collect`` the timings (envs,
kernels, SB3 training, memory), ``against`` the side-by-side run of a git revision and
the working tree, and ``report`` the Markdown."""
