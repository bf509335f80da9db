"""Learning algorithms. Each module exposes `train(ctx: RunContext) -> Agent` (see rrl_bench.core.context)."""
