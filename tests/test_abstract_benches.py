"""The abstract backends' benchmarks: reference returns and the tick-rate harness."""

from __future__ import annotations

import json

import pytest

from eval.bench import abstract_speed, optimal


def test_discounted_return_counts_from_tick_zero():
    assert optimal.discounted([1.0, 1.0, 1.0], 0.5) == 1.75
    assert optimal.discounted([], 0.9) == 0.0


def test_reference_returns_of_the_scripted_policies():
    bp = optimal.evaluate("BoxPushing-v0", "abstract", {"grid_size": 10, "actions": "macro"}, 5)
    # reference dynamics: 9 ticks to the big-box spots (greedy Move_to), 4 pushing
    assert bp["episodes"] == 1 and bp["ticks"] == 13 and bp["success_rate"] == 1.0
    assert bp["return_gamma_0.95"] == pytest.approx(
        sum(-0.1 * 0.95**t for t in range(13)) + 100 * 0.95**12)
    wh = optimal.evaluate("WarehouseToolDelivery-v0", "abstract", {"turtlebot_speed": 0.6}, 5)
    assert wh["ticks"] == 40 and wh["return_gamma_1"] == pytest.approx(260.0)  # optimal
    ct = optimal.evaluate("CaptureTarget-v0", "abstract", {"grid_size": 4, "actions": "macro"},
                          20)
    assert ct["episodes"] == 20 and 0.8 <= ct["success_rate"] <= 1.0
    assert 0.0 < ct["return_gamma_0.95"] < 1.0 and ct["return_gamma_0.95_sem"] > 0.0


def test_optimal_cli_writes_json(tmp_path, capsys):
    path = tmp_path / "opt.json"
    assert optimal.main(["--backend", "abstract", "--domain", "WarehouseToolDelivery-v0",
                         "--json", str(path)]) == 0
    data = json.loads(path.read_text())
    rows = data["results"]["WarehouseToolDelivery-v0"]["macro"]
    assert set(rows) == {"v=0.6", "v=0.8"} and rows["v=0.8"]["ticks"] == 37
    assert "WarehouseToolDelivery-v0" in capsys.readouterr().out
    with pytest.raises(SystemExit):
        optimal.main(["--domain", "Nope-v0"])


def test_optimal_skips_domains_without_a_backend(capsys, monkeypatch):
    monkeypatch.setitem(optimal.ENVS, "CaptureTarget-v0",
                        {"mujoco": None, "abstract": optimal.ENVS["CaptureTarget-v0"]["abstract"]})
    assert optimal.measure("mujoco", 1, ["CaptureTarget-v0"]) == {}
    assert "no 'mujoco' backend" in capsys.readouterr().out


def test_tick_rate_harness(tmp_path):
    rate = abstract_speed.ticks_per_second("BoxPushing-v0", ticks=2000, repeats=1,
                                           grid_size=10)
    assert rate["cpu"] > 1000 and rate["wall"] > 1000
    with pytest.raises(ValueError, match="ticks"):
        abstract_speed.ticks_per_second("BoxPushing-v0", ticks=0)
    path = tmp_path / "speed.json"
    assert abstract_speed.main(["--ticks", "300", "--repeats", "1", "--json", str(path)]) == 0
    data = json.loads(path.read_text())
    assert set(data["random_actions"]) == {c[0] for c in abstract_speed.CASES}


def test_sim_bench_backend_abstract_measures_every_domain(tmp_path):
    """`python -m eval.bench.sim --backend abstract` (no --env) reports each abstract domain."""
    from eval.bench import sim

    path = tmp_path / "abstract.json"
    assert sim.main(["--backend", "abstract", "--ticks", "2000", "--repeats", "1",
                     "--json", str(path)]) == 0
    rates = json.loads(path.read_text())["abstract_ticks_per_s"]
    assert {k.split()[0] for k in rates} == {
        "BoxPushing-v0", "CaptureTarget-v0", "WarehouseToolDelivery-v0"}
    assert all(r["ticks_per_cpu_s"] > 1000 for r in rates.values())


def test_optimal_cli_prints_capture_target_means_with_their_standard_error(capsys):
    assert optimal.DEFAULT_EPISODES["abstract"] >= 2000
    assert optimal.main(["--backend", "abstract", "--domain", "CaptureTarget-v0",
                         "--episodes", "30"]) == 0
    lines = [ln for ln in capsys.readouterr().out.splitlines() if "CaptureTarget" in ln]
    assert len(lines) == 4  # macro and primitive, sizes 4 and 10
    assert all("g=0.95:" in ln and "+-" in ln and "(30 ep.)" in ln for ln in lines)


def test_randomization_bench_reports_success_and_failure_reasons(tmp_path):
    from eval.bench import randomization

    out = tmp_path / "r.json"
    assert randomization.main(["--episodes", "2", "--cases", "CaptureTarget 4x4",
                               "--json", str(out)]) == 0
    doc = json.loads(out.read_text())
    (r,) = doc["results"]
    assert r["case"] == "CaptureTarget 4x4" and r["episodes"] == 2
    assert 0.0 <= r["success_rate"] <= 1.0 and r["nominal"]["success"]
    assert doc["command"].startswith("python -m eval.bench.randomization")
    with pytest.raises(SystemExit):
        randomization.main(["--cases", "Nowhere"])
