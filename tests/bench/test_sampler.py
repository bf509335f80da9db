"""`rrl-bench bench sampler` at tiny sizes: every stage, the ceiling and each layout are measured."""
import pytest

from rrl_bench.bench.sampler import format_text, run_bench


@pytest.mark.slow
def test_sampler_bench_measures_stages_ceiling_and_layouts():
    res = run_bench("adroit/door", ["resnet18"], "random", n_envs=2, image_size=16, shadow_size=0, steps=2,
                    repeats=1, layouts=["simple", "overlapped,workers=2,render_threads=0"], naive=False,
                    torch_threads=[1, 2])
    row = res["encoders"][0]
    assert {"physics", "render_lp0", "encode_1thread", "policy"} <= set(row["stages"])
    # 2-step episodes render 3 frames per 2 samples: the reset frame is counted in the ceiling
    assert row["one_core_ms_per_sample"]["render"] == pytest.approx(1.5e3 / row["stages"]["render_lp0"])
    assert row["ceiling"] == pytest.approx(res["cores"] * 1e3 / sum(row["one_core_ms_per_sample"].values()))
    assert set(row["layouts"]) == {f"{spec} torch_threads={t}" for spec in ("simple,workers=0",
                                                                           "overlapped,workers=2,render_threads=0")
                                   for t in (1, 2)}
    assert all(r["samples_per_s"] > 0 and r["cpu_ms_per_sample"] > 0 for r in row["layouts"].values())
    assert "torch_threads=2" in format_text(res)
