"""Build the demo sets checked in under demos/ (the paper's 25 demonstrations per task).

    python -m rrl_bench.demos.reference_sets ../shared/third_party/hand_dapg [--out demos]

- adroit/door, hammer, pen, relocate: 25 successful episodes of the released DAPG policies
  (every Adroit method's default set).
- adroit/door "human": the 25 human demos of the hand_dapg release, imported by state
  (rebuild.py "observed" mode); the paper's literal door setting, for the methods that name
  it (MethodSpec.demo_set, DATASETS).
- mjrl/peg-insertion, mjrl/reacher: 25 episodes of Meta-World's scripted policies.
- robosuite/lift, stack, door, pick-place-can: 25 episodes of the project's scripted Panda experts
  (`rrl_bench/demos/experts/panda.py`; build them alone with `--robosuite`).

Expert sets are named by `get_demos`' content hash, so runs find them without generating;
a smaller n (the smoke profile's 3) is their first n episodes.
"""
from __future__ import annotations

import argparse
from pathlib import Path

from rrl_bench.demos.experts.released import SOURCE
from rrl_bench.demos.format import save_demos
from rrl_bench.demos.generate import CHECKED_IN_DIR, DATASETS, get_demos

N = 25
ROBOSUITE_TASKS = ("robosuite/lift", "robosuite/stack", "robosuite/door", "robosuite/pick-place-can")
EXPERT_TASKS = ("adroit/door", "adroit/hammer", "adroit/pen", "adroit/relocate", "mjrl/peg-insertion", "mjrl/reacher",
                *ROBOSUITE_TASKS)
HUMAN_DOOR = "door-v0_demos.pickle"


def build(hand_dapg: Path, out: Path = CHECKED_IN_DIR, workers: int = 1) -> list[Path]:
    from dataclasses import replace

    from rrl_bench.demos.pickle_import import import_pickle

    human = import_pickle(hand_dapg / HUMAN_DOOR, "adroit/door", progress=True)
    provenance = {**SOURCE, "source_path": f"dapg/demonstrations/{HUMAN_DOOR}", "collected_by": "human teleoperation"}
    human = replace(human, source={**human.source, **provenance, "path": HUMAN_DOOR})
    written = [save_demos(human, out / DATASETS["adroit/door"]["human"]).path]
    return written + build_expert_sets(EXPERT_TASKS, out, workers)


def build_expert_sets(tasks, out: Path = CHECKED_IN_DIR, workers: int = 1) -> list[Path]:
    return [get_demos(t, N, seed=0, cache_dir=out, workers=workers, progress=True, source="expert").path
            for t in tasks]


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("hand_dapg", type=Path, nargs="?", help="folder with the hand_dapg release files")
    parser.add_argument("--out", type=Path, default=CHECKED_IN_DIR)
    parser.add_argument("--workers", type=int, default=1)
    parser.add_argument("--robosuite", nargs="*", metavar="TASK", default=None,
                        help="build only these robosuite sets (all of ROBOSUITE_TASKS if none named)")
    args = parser.parse_args(argv)
    if args.robosuite is not None:
        paths = build_expert_sets(args.robosuite or ROBOSUITE_TASKS, args.out, args.workers)
    elif args.hand_dapg is None:
        parser.error("give the hand_dapg folder, or --robosuite")
    else:
        paths = build(args.hand_dapg, args.out, args.workers)
    for path in paths:
        print(f"wrote {path}")


if __name__ == "__main__":
    main()
