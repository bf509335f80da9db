"""scripts/recount_sac_flops.py gives a finished run the FLOPs its trainer would have counted."""
from __future__ import annotations

import json

import pytest

from rrl_bench.core.context import RunContext
from rrl_bench.algos.sac import trainer as sac
from rrl_bench.core.methods import get_method
from rrl_bench.core.profiles import PROFILES
from rrl_bench.core.store import RunSpec, RunStore
from rrl_bench.tasks import get_task


def test_recount_equals_what_training_counted(tmp_path, load_script):
    spec = RunSpec("dmc/cartpole-swingup", "FERM", 0, "smoke", encoder_weights="none")
    ctx = RunContext(spec, get_method("FERM"), get_task(spec.task), PROFILES["smoke"], RunStore(tmp_path).begin(spec))
    prov = sac.train(ctx).provenance()
    counted = prov.pop("flops")
    (ctx.run_dir / "provenance.json").write_text(json.dumps(prov))  # as a run trained before the counts

    script = load_script("recount_sac_flops")
    assert script.main([str(ctx.run_dir), "--write"]) == 0
    recounted = json.loads((ctx.run_dir / "provenance.json").read_text())["flops"]
    assert "recount_sac_flops.py" in recounted.pop("recounted")
    assert recounted == pytest.approx(counted)
    assert recounted["contrastive"] > 0 and recounted["total"] > recounted["updates"]


def test_recount_refuses_a_run_without_sac_records(tmp_path, load_script):
    (tmp_path / "spec.json").write_text(json.dumps({"task": "adroit/door", "method": "DAPG(State)", "seed": 0,
                                                    "profile": "cpu", "encoder_weights": "none"}))
    (tmp_path / "provenance.json").write_text(json.dumps({"algorithm": "dapg"}))
    with pytest.raises(SystemExit, match="not a finished SAC-family run"):
        load_script("recount_sac_flops").recount(tmp_path)
