"""`rrl-bench demos generate|import|show`."""
from __future__ import annotations

from pathlib import Path

import click
import numpy as np


def _fail(e: Exception):
    raise click.ClickException(str(e).splitlines()[0]) from None


@click.group(help="Generate, import and inspect demonstrations.")
def cli():
    pass


@cli.command(help="Generate (or reuse from the cache) expert demos for a task.")
@click.option("--task", "task_id", required=True, help="task id, e.g. mjrl/peg-insertion")
@click.option("--n", "n", type=int, default=25, show_default=True, help="successful episodes to keep")
@click.option("--seed", type=int, default=0, show_default=True)
@click.option("--cache-dir", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="cache folder [default: $RRL_BENCH_CACHE/demos or ~/.cache/rrl-bench/demos]")
@click.option("--out", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="also write the set to this file")
@click.option("--workers", type=int, default=1, show_default=True, help="parallel episode workers")
@click.option("--max-attempts", type=int, default=None, help="give up after this many episodes [default: 4n+10]")
def generate(task_id, n, seed, cache_dir, out, workers, max_attempts):
    from rrl_bench.demos.format import save_demos
    from rrl_bench.demos.generate import GenerateConfig, default_cache_dir, find_cached, get_demos

    try:
        cached = find_cached(GenerateConfig(task_id, n, seed, max_attempts, workers), cache_dir or default_cache_dir())
        ds = get_demos(task_id, n, seed, cache_dir, workers=workers, max_attempts=max_attempts, progress=True,
                       source="expert")
        if out is not None:
            ds = save_demos(ds, out)
    except ValueError as e:
        _fail(e)
    m = ds.metadata
    click.echo(f"{'reused' if cached else 'wrote'} {ds.path}")
    click.echo(f"{task_id}: {len(ds)} demos from {ds.source['name']} ({ds.source['version']}); expert success "
               f"{m['kept']}/{m['attempts']} = {m['expert_success_rate']:.0%}, {m['seconds_per_episode']:.2f} s/episode")


@cli.command(help="Measure an expert: success rate and seconds per episode over a fixed number of episodes.")
@click.option("--task", "task_id", required=True)
@click.option("--episodes", type=int, default=20, show_default=True)
@click.option("--seed", type=int, default=0, show_default=True)
@click.option("--workers", type=int, default=1, show_default=True)
@click.option("--json", "as_json", is_flag=True, help="print the result as JSON")
def measure(task_id, episodes, seed, workers, as_json):
    import json

    from rrl_bench.demos.generate import measure_expert

    try:
        r = measure_expert(task_id, episodes, seed, workers, progress=not as_json)
    except ValueError as e:
        _fail(e)
    if as_json:
        click.echo(json.dumps(r))
    else:
        click.echo(f"{task_id}: {r['expert']} solved {round(r['success_rate'] * episodes)}/{episodes} = "
                   f"{r['success_rate']:.0%}, {r['seconds_per_episode']:.3f} s/episode (1 core, no rendering)")


@cli.command("bc-probe", help="Can BC imitate a demo set? Trains the paper's BC ((256, 256), batch 32, lr 1e-3) "
                               "and reports closed-loop success on fixed reset seeds.")
@click.option("--task", "task_id", default=None, help="task id (its default demo set) [or give --file]")
@click.option("--file", "path", type=click.Path(dir_okay=False, path_type=Path), default=None, help="a demo file")
@click.option("--demos", "n", type=int, default=25, show_default=True, help="demos to train on (the set's first n)")
@click.option("--source", default="default", show_default=True,
              help="default (= expert): the task's expert, the set runs use unless a method names another; "
                   "or a recorded set of the task, e.g. human for adroit/door")
@click.option("--episodes", type=int, default=20, show_default=True, help="evaluation episodes per BC seed")
@click.option("--epochs", type=int, default=5, show_default=True, help="BC epochs (5 = the paper)")
@click.option("--bc-seeds", default="0", show_default=True, help="comma-separated BC seeds")
@click.option("--json", "as_json", is_flag=True, help="print the result as JSON")
def bc_probe(task_id, path, n, source, episodes, epochs, bc_seeds, as_json):
    import json

    import torch

    from rrl_bench.algos.dapg.bc_probe import probe_demoset
    from rrl_bench.demos.format import load_demos
    from rrl_bench.demos.generate import first_n, get_demos

    if (task_id is None) == (path is None):
        raise click.UsageError("give exactly one of --task and --file")
    torch.set_num_threads(1)  # batch-32 updates are overhead-bound; more threads only contend
    try:
        if path:
            ds = load_demos(path)
            ds = first_n(ds, min(n, len(ds)))
        else:
            ds = get_demos(task_id, n, source=source)
        r = probe_demoset(ds, episodes, epochs, [int(s) for s in bc_seeds.split(",")])
    except ValueError as e:
        _fail(e)
    if as_json:
        click.echo(json.dumps(r))
        return
    d = r["demos"]
    click.echo(f"{r['task']}: {d['n']} demos ({d['kind']}: {d['name']}, {d['file']}), demo success "
               f"{r['demo_success']:.0%}; BC {epochs} epochs -> {r['success_rate']:.0%} closed loop "
               f"(solved per BC seed: {', '.join(f'{k}/{episodes}' for k in r['solved_per_seed'])}; {r['seconds']} s)")


@cli.command("import", help="Import a Minari dataset (id, folder or main_data.hdf5) or a hand_dapg pickle.")
@click.argument("source")
@click.option("--task", "task_id", default=None, help="task id [default: inferred from the dataset]")
@click.option("--long", type=click.Choice(["keep", "truncate"]), default="keep", show_default=True,
              help="episodes longer than the task horizon: keep whole, or truncate to the horizon")
@click.option("--out", type=click.Path(dir_okay=False, path_type=Path), required=True, help="demo file to write")
def import_(source, task_id, long, out):
    from rrl_bench.demos.format import save_demos
    from rrl_bench.demos.minari_import import import_minari
    from rrl_bench.demos.pickle_import import import_pickle

    reader = import_pickle if Path(source).suffix in (".pickle", ".pkl") else import_minari
    try:
        ds = save_demos(reader(source, task_id, long, progress=True), out)
    except ValueError as e:
        _fail(e)
    click.echo(f"wrote {ds.path}")
    _summary(ds)


@cli.command(help="Print a demo file's episodes, lengths, success rate and source.")
@click.argument("path", type=click.Path(dir_okay=False, path_type=Path))
@click.option("--episodes/--no-episodes", default=True, show_default=True, help="one line per episode")
def show(path, episodes):
    from rrl_bench.demos.format import load_demos

    try:
        ds = load_demos(path)
    except ValueError as e:
        _fail(e)
    _summary(ds)
    if episodes:
        steps = _success_steps(ds.task_id)
        click.echo(f"{'ep':>4} {'seed':>11} {'length':>6} {'goal steps':>10} {'solved':>6} {'return':>9}")
        for i, ep in enumerate(ds.episodes):
            seed = "-" if ep.seed is None else ep.seed
            click.echo(f"{i:>4} {seed:>11} {ep.length:>6} {int(ep.success.sum()):>10} "
                       f"{'yes' if ep.solved(steps) else 'no':>6} {ep.rewards.sum():>9.2f}")


def _summary(ds):
    lengths = np.array([e.length for e in ds.episodes])
    src = ds.source
    name = f"expert {src.get('name')} ({src.get('version')})" if src.get("kind") == "expert" else \
        f"dataset {src.get('id')} ({src.get('format')}, version {src.get('version')})"
    click.echo(f"task {ds.task_id} (horizon {ds.horizon}); source: {name}")
    click.echo(f"{len(ds)} episodes, length min/mean/max {lengths.min()}/{lengths.mean():.1f}/{lengths.max()}, "
               f"{int((lengths > ds.horizon).sum())} longer than the horizon; "
               f"success rate {ds.success_rate(_success_steps(ds.task_id)):.0%}")
    m = ds.metadata
    if "expert_success_rate" in m:
        click.echo(f"expert success {m['kept']}/{m['attempts']} = {m['expert_success_rate']:.0%}, "
                   f"{m['seconds_per_episode']:.2f} s/episode")
    click.echo(f"sim_state keys: {', '.join(sorted(ds.episodes[0].sim_states))}")


def _success_steps(task_id: str) -> int:
    from rrl_bench.tasks import get_task

    return get_task(task_id).success_steps or 0
