"""`python -m rrl_bench.cli`: the console entry point."""
from rrl_bench.cli import entry

entry()
