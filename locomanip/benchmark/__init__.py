"""The benchmark: every headline measure over seeds, with 95 % intervals and gates
(``python -m locomanip.benchmark``; ``run.py`` says what it writes, ``docs/benchmark.md`` the
protocol)."""
