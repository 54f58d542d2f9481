from locomanip.benchmark.run import main
from locomanip.cli import run_cli

run_cli(main, "locomanip.benchmark")
