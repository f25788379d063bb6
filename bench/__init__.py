"""The harness's benchmarks: each script times two or more sides in one run and reports their ratios.

A bench never asserts an absolute time: machines differ and a shared one drifts, so every figure it
prints that matters is a ratio of sides measured in the same run, alternated (ABBA) or each in a
fresh process where one side's caches, allocator settings or imports could help the other.
:mod:`bench.common` holds the helpers they share: fresh-process timing, alternating sides, medians
and ratios, per-call timing, and an earlier commit checked out into a git worktree.

Run a bench from the repository root as a module: ``python -m bench.NAME [--help]``, e.g.
``.venv/bin/python -m bench.bench_dqn --steps 6000 --rounds 3``; ``make bench`` runs the usual set.
"""
