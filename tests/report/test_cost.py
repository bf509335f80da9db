"""Compute cost: phases from the curve, FLOPs from provenance, linear 4M projection."""
import json

import pytest

from rrl_bench.report.cost import PROJECT_STEPS, suite_costs, train_phases

from .synth import make_suite


def test_dapg_and_sac_curves_give_phases_and_steps(tmp_path):
    path = make_suite(tmp_path, tasks=("adroit/relocate",), methods=("RRL", "FERM"), seeds=(0,))
    costs = {c.method: c for c in suite_costs(json.loads(path.read_text()), tmp_path)}
    rrl, ferm = costs["RRL"], costs["FERM"]
    # DAPG style: 10 rows of samples 400..4000, iteration_s 4.5 of which phases sum to 4.0
    assert rrl.env_steps == 4000 and rrl.train_total_s == pytest.approx(45.0)
    assert rrl.train_phases_s == pytest.approx({"simulate": 5.0, "render": 10.0, "encode": 20.0, "policy": 2.5,
                                                "update": 2.5, "other": 5.0})
    assert rrl.learning_s == pytest.approx(30.0)  # encode + policy + update + other: no simulate, no render
    # relocate has three cameras: frames and total FLOPs scale with them
    assert rrl.cameras == 3 and rrl.frames == 12000 and rrl.total_flops == pytest.approx(3.6e9 * 12000)
    assert rrl.projected_s()["encode"] == pytest.approx(20.0 * PROJECT_STEPS / 4000)
    assert rrl.device == "cpu on x86_64"
    # SAC style: env_steps column and wall_s totals; FERM has no frozen encoder, so no FLOPs
    assert ferm.env_steps == 10000 and ferm.train_total_s == pytest.approx(75.0)
    assert set(ferm.train_phases_s) == {"simulate", "render", "encode", "update", "other"}
    assert ferm.flops_per_frame is None and ferm.total_flops is None
    assert ferm.eval_s["total"] == pytest.approx(3 * 2.5)  # three conditions


def test_projection_is_linear_in_steps(tmp_path):
    path = make_suite(tmp_path, tasks=("adroit/door",), methods=("DAPG(State)",), seeds=(0,))
    c = suite_costs(json.loads(path.read_text()), tmp_path)[0]
    half, full = c.projected_s(PROJECT_STEPS // 2), c.projected_s()
    assert {k: 2 * v for k, v in half.items()} == pytest.approx(full)
    assert sum(full.values()) == pytest.approx(c.train_total_s * PROJECT_STEPS / c.env_steps)


def test_no_curve_means_no_steps_and_no_projection():
    phases, total = train_phases([])
    assert (phases, total) == ({}, 0)


def test_a_shared_encoder_build_is_shown_beside_the_runs_seconds_not_in_them(tmp_path):
    from rrl_bench.report.leaderboard import rows_from_summary
    from rrl_bench.report.summary import build
    from rrl_bench.report.tables import cost_table

    vae_build = {"vae": {"collect_s": 700.0, "train_s": 1700.0}}
    path = make_suite(tmp_path, tasks=("adroit/hammer",), methods=("RRL(VAE)", "RRL"), seeds=(0, 1),
                      prov={"RRL(VAE)": vae_build})
    results = json.loads(path.read_text())
    costs = {(c.method, c.seed): c for c in suite_costs(results, tmp_path)}
    vae, rrl = costs["RRL(VAE)", 0], costs["RRL", 0]
    assert vae.pretrain_s == {"vae collect": 700.0, "vae train": 1700.0} and vae.pretrain_total_s == 2400.0
    assert rrl.pretrain_s == {} and rrl.pretrain_total_s == 0.0

    table = cost_table({"cost": [c.to_dict() for c in costs.values()]})
    col = table.header.index("encoder build s")
    cells = {row[1]: row[col] for row in table.rows}
    assert cells == {"RRL(VAE)": "2400.0", "RRL": "-"}  # one build per task, not one per seed

    summary = build(results, tmp_path, reps=50)[0]
    compute = {r["method"]: r["compute"] for r in rows_from_summary(summary, allow_unofficial=True)}
    assert "+ 2400 s encoder build/task" in compute["RRL(VAE)"] and "encoder build" not in compute["RRL"]



def test_the_compute_cost_figure_draws_a_shared_build_only_where_one_was_made(tmp_path):
    from rrl_bench.report.figures import compute_cost

    with_vae = make_suite(tmp_path / "a", tasks=("adroit/hammer",), methods=("RRL(VAE)", "RRL"), seeds=(0,),
                          prov={"RRL(VAE)": {"vae": {"collect_s": 700.0, "train_s": 1700.0}}})
    without = make_suite(tmp_path / "b", tasks=("adroit/hammer",), methods=("RRL",), seeds=(0,))
    fig = compute_cost(suite_costs(json.loads(with_vae.read_text()), tmp_path / "a"))
    assert "encoder's build" in fig.caption and fig.png.startswith(b"\x89PNG")
    assert "encoder's build" not in compute_cost(suite_costs(json.loads(without.read_text()), tmp_path / "b")).caption
