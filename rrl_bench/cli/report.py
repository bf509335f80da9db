"""`rrl-bench report`, `rrl-bench compare` and `rrl-bench leaderboard` (mounted by rrl_bench.cli)."""
from __future__ import annotations

import sys
from pathlib import Path

import click

from rrl_bench.report.load import ReportInputError


def _fail(msg: str, code: int) -> None:
    click.echo(f"Error: {msg}", err=True)
    sys.exit(code)


@click.command("report")
@click.argument("paths", metavar="RUNS_OR_SUITE_DIR...", nargs=-1, required=True,
                type=click.Path(exists=True, path_type=Path))
@click.option("--out", "out_dir", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="output folder (default: <suite dir>/report); needed when joining")
@click.option("--join", "join_all", is_flag=True,
              help="join every suite under the paths into one report (implied by several paths)")
@click.option("--name", default=None, help="name of a joined report (its suite id is <name>-<profile>)")
@click.option("--no-gallery", is_flag=True, help="skip rendering the distractor gallery")
@click.option("--reps", default=2000, show_default=True, type=click.IntRange(100, 100_000),
              help="bootstrap replicates")
def report(paths, out_dir, join_all, name, no_gallery, reps):
    """Write index.html, report.md, results.json and headline.png for a suite directory, for every suite
    in a run store, or for several suites (results files, suite directories) joined into one report."""
    from rrl_bench.report import write_report
    from rrl_bench.report.load import suite_dirs

    try:
        if len(paths) > 1 or join_all or name:
            if not out_dir:
                raise ReportInputError("joining suites into one report needs --out")
            click.echo(write_report(list(paths), out_dir, gallery=not no_gallery, reps=reps, name=name))
            return
        dirs = suite_dirs(paths[0])
        if out_dir and len(dirs) > 1:
            raise ReportInputError(f"{paths[0]} holds {len(dirs)} suites; --out needs a single suite directory "
                                   "(or --join to join them into one report)")
        for d in dirs:
            click.echo(write_report(d, out_dir, gallery=not no_gallery, reps=reps))
    except ReportInputError as exc:
        _fail(str(exc), 2)


@click.command("compare")
@click.argument("results", type=click.Path(path_type=Path))
@click.option("--baseline", required=True, type=click.Path(path_type=Path),
              help="baseline: a report results.json (e.g. reports/baselines/smoke.json) or a suite results.json")
@click.option("--tolerance", multiple=True, metavar="[METRIC=]VALUE[%]",
              help="band per metric (success in points, return in return units or %% of the baseline); "
                   "repeatable; default: success=5, return=max(1, 5%%)")
@click.option("--one-sided", is_flag=True, help="only drops fail; rises beyond the band pass")
@click.option("--write-baseline", is_flag=True, help="write RESULTS' scores to --baseline instead of comparing")
def compare(results, baseline, tolerance, one_sided, write_baseline):
    """CI gate: Markdown table of baseline vs now; exit 0 pass, 1 regression, 2 unusable input."""
    from rrl_bench.report import compare as cmp

    try:
        if write_baseline:
            click.echo(f"baseline: {_write_baseline(results, baseline)}")
            return
        bands = cmp.parse_tolerance(tolerance or cmp.DEFAULT_TOLERANCE)
        rows = cmp.compare(cmp.load_scores(results), cmp.load_scores(baseline), bands, one_sided)
    except ValueError as exc:  # ReportInputError and bad --tolerance
        _fail(str(exc), 2)
    click.echo(cmp.markdown(rows, bands))
    sys.exit(0 if cmp.passed(rows) else 1)


def _write_baseline(results: Path, baseline: Path) -> Path:
    """The scores of a suite (not its timings, which vary by machine) as a committed baseline."""
    from rrl_bench.report.load import load_results
    from rrl_bench.report.summary import build
    from rrl_bench.util.files import atomic_write_json

    data, root = load_results(results)
    summary, _, _ = build(data, root)
    keep = ("kind", "schema", "suite", "suite_id", "profile", "official", "unofficial_reasons", "conditions",
            "eval_episodes", "seeds", "tasks", "methods", "encoder_weights", "code_version", "bootstrap", "scores")
    out = {k: summary[k] for k in keep}
    from rrl_bench.report.compare import load_scores

    out["scores"] = load_scores(results)  # what the gate compares, returns of success tasks included
    out["regenerate"] = ("rrl-bench run --suite smoke --store runs --no-report && rrl-bench compare "
                         f"runs/{summary['suite_id']}/results.json --baseline {baseline} --write-baseline")
    atomic_write_json(baseline, out)
    baseline.chmod(0o644)
    return baseline


@click.group("leaderboard")
def leaderboard():
    """Add to and show leaderboard.csv (schema: rrl_bench/report/leaderboard.py)."""


_FILE = click.option("--file", "path", type=click.Path(dir_okay=False, path_type=Path), default=Path("leaderboard.csv"),
                     show_default=True, help="the leaderboard CSV")


@leaderboard.command("add")
@click.argument("results", type=click.Path(path_type=Path))
@_FILE
@click.option("--allow-unofficial", is_flag=True, help="accept smoke-profile and random-weights rows (labelled)")
@click.option("--replace", is_flag=True, help="drop earlier rows of the same suite, task, method, weights, "
              "condition and metric first (a suite re-added with more runs in)")
def add(results, path, allow_unofficial, replace):
    """Append the scores of a suite results.json or report results.json."""
    from rrl_bench.report import leaderboard as lb

    try:
        summary = _summary_of(results)
        added, dup, replaced = lb.append(path, lb.rows_from_summary(summary, allow_unofficial), replace=replace)
    except (ValueError, OSError) as exc:
        _fail(str(exc).splitlines()[0], 2 if isinstance(exc, ReportInputError) else 1)
    click.echo(f"{path}: added {added} rows" + (f", skipped {dup} already present" if dup else "")
               + (f", replaced {replaced} earlier rows" if replaced else ""))


@leaderboard.command("add-paper")
@_FILE
def add_paper(path):
    """Append the paper's reference rows (Table I, released RRL Adroit logs); present rows are skipped."""
    from rrl_bench.report import leaderboard as lb
    from rrl_bench.report.paper import paper_rows

    added, dup, _ = lb.append(path, paper_rows())
    click.echo(f"{path}: added {added} rows" + (f", skipped {dup} already present" if dup else ""))


@leaderboard.command("show")
@_FILE
@click.option("--task", default=None, help="only this task id")
@click.option("--condition", default=None, help="only this condition id")
def show(path, task, condition):
    """Ranked table per task x condition x metric, best mean first."""
    from rrl_bench.report import leaderboard as lb
    from rrl_bench.report.markdown import md_table

    try:
        rows = lb.ranked(lb.read(path), task, condition)
    except (lb.LeaderboardError, OSError) as exc:
        _fail(str(exc).splitlines()[0], 1)
    if not rows:
        click.echo("no rows" + (f" for task {task}" if task else "") + (f" under {condition}" if condition else ""))
        return

    def num(x, fmt="{:.1f}"):
        return "" if x is None else fmt.format(x)

    click.echo(md_table(("rank", "task", "condition", "metric", "method", "weights", "mean", "interval", "seeds",
                         "env steps", "source", "suite"),
                        [(str(k), r["task"], r["condition"], r["metric"], r["method"], r["weights"], num(r["mean"]),
                          f"[{num(r['ci_low'])}, {num(r['ci_high'])}]", num(r["n_seeds"], "{:.0f}"),
                          num(r["env_steps"], "{:.0f}"), r["source"], r["suite"]) for k, r in rows]))


def _summary_of(path: Path) -> dict:
    from rrl_bench.report.load import check_results, load_results, read_json_file
    from rrl_bench.report.summary import build, is_summary

    data = read_json_file(path)
    if is_summary(data):
        return data
    check_results(data, path)
    data, root = load_results(path)
    return build(data, root)[0]
