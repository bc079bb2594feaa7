"""``python -m eval.q_probe``: the Q-values it reports are the acting network's."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch

from eval import q_probe
from eval.evaluate import load_policy
from macmujoco.cli import main

TINY = ["--backend", "abstract", "--grid-size", "4", "--horizon", "30", "--episodes", "6",
        "--eval-every", "3", "--checkpoint-every", "3", "--batch-size", "8",
        "--replay-capacity", "3000", "--eps-decay-episodes", "6", "--set", "mlp_sizes=[16]",
        "--set", "rnn_hidden=16", "--head-size", "16", "--quiet", "--no-video", "--no-plot"]


@pytest.fixture(scope="module")
def dec_run(tmp_path_factory):
    run = tmp_path_factory.mktemp("probe") / "dec"
    assert main(["train", "--algo", "dec-hddrqn", *TINY, "--out", str(run)]) == 0
    return run


def test_probe_reports_the_networks_q_values_and_follows_a_script(dec_run):
    out = q_probe.probe(dec_run, script=[[2, 4], [3, 4]])
    first = [d for d in out["decisions"] if d["tick"] == 0]
    assert [d["action"] for d in first] == [2, 3]
    assert all(d["action"] == 4 for d in out["decisions"] if d["tick"] > 0)
    # the first decision's Q-values: the agent's own network from the zero state
    _, learner, _ = load_policy(dec_run)
    for i, d in enumerate(first):
        x = torch.zeros(1, 1, 1, learner.nets.in_dim)
        x[..., :len(d["obs"])] = torch.tensor(d["obs"])
        q = learner.nets(x, None, agent=i)[0].view(-1)[:len(d["q"])]
        np.testing.assert_allclose(d["q"], q.detach().numpy(), rtol=1e-6, atol=1e-6)


def test_cli_writes_json_and_refuses_bad_scripts(dec_run, tmp_path, capsys):
    path = tmp_path / "p.json"
    q_probe.main([str(dec_run), "--json", str(path)])
    d = json.loads(path.read_text())
    assert d["script"] is None and d["decisions"] and "discounted return" in capsys.readouterr().out
    with pytest.raises(SystemExit):
        q_probe.main([str(dec_run), "--script", "2,4"])   # one plan for two agents


def test_a_centralised_run_is_refused(tmp_path):
    run = tmp_path / "cen"
    assert main(["train", "--algo", "cen-ddrqn", *TINY, "--out", str(run)]) == 0
    with pytest.raises(ValueError, match="centralised"):
        q_probe.probe(run)
