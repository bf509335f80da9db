"""Record the VAE build in a finished RRL(VAE) run that was trained before runs recorded it.

    python scripts/record_vae_build.py reports/reference/_store/<run-id> --vae-store /path/to/store [--write]

Such a run's provenance names its VAE by the absolute path it was loaded from. The entry is
looked up by that path's directory name (its cache key) in the store that built it, and is
accepted only if its weights hash is the one the run loaded. `--write` then stores the record
a run makes today (`vae`: entry, sizes, collect and train seconds) in the run's
provenance.json, with the source made relative to the store and `recorded` saying how.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from rrl_bench.algos.dapg.vae_encoder import build_record
from rrl_bench.core.store import RunStore
from rrl_bench.util.files import atomic_write_json


def record(run_dir: Path, vae_store: Path) -> dict:
    prov = json.loads((run_dir / "provenance.json").read_text())
    if prov.get("encoder") != "vae" or not prov.get("source"):
        raise SystemExit(f"{run_dir}: provenance.json names no VAE weights file: not an RRL(VAE) run")
    entry = RunStore(vae_store).vae_dir / Path(prov["source"]).parent.name
    if not (entry / "meta.json").is_file():
        raise SystemExit(f"{run_dir}: no VAE entry {entry} (pass the store that built it as --vae-store)")
    vae = build_record(entry, vae_store)
    if vae["weights_sha256"] != prov.get("sha256"):
        raise SystemExit(f"{run_dir}: entry {entry} holds weights {vae['weights_sha256'][:12]}, "
                         f"the run loaded {str(prov.get('sha256'))[:12]}")
    return {**vae, "recorded": "after the run, from the entry's meta.json (scripts/record_vae_build.py)"}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run_dirs", nargs="+", type=Path)
    ap.add_argument("--vae-store", type=Path, required=True, help="the run store whose VAE folder built the VAE")
    ap.add_argument("--write", action="store_true", help="store the record in each run's provenance.json")
    args = ap.parse_args(argv)
    for run_dir in args.run_dirs:
        vae = record(run_dir, args.vae_store)
        print(json.dumps({"run": str(run_dir), "vae": vae}))
        if args.write:
            path = run_dir / "provenance.json"
            prov = json.loads(path.read_text())
            atomic_write_json(path, {**prov, "source": f"{vae['entry']}/weights.pt", "vae": vae})
    return 0


if __name__ == "__main__":
    sys.exit(main())
