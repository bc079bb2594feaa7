"""learners.config: validation naming the bad field, YAML, presets and key=value overrides."""

from __future__ import annotations

import pytest

from learners.config import ALGOS, Config, field_names, parse_override, preset_names


def test_defaults_are_valid_and_round_trip_through_yaml(tmp_path):
    cfg = Config()
    path = tmp_path / "c.yaml"
    cfg.to_yaml(path)
    assert Config.from_yaml(path) == cfg
    custom = cfg.replace(mlp_sizes=(64, 64), env_options={"turtlebot_speed": 0.8},
                         grid_size=None, horizon=60)
    custom.to_yaml(path)
    assert Config.from_yaml(path) == custom
    assert Config.from_yaml(path).mlp_sizes == (64, 64)


def test_preset_names_list_the_shipped_presets():
    assert {"boxpushing_dec", "boxpushing_cen", "boxpushing_primitive", "capturetarget_dec",
            "warehouse_dec", "warehouse_cen", "quick"} <= set(preset_names())


@pytest.mark.parametrize("name", preset_names())
def test_presets_load(name):
    cfg = Config.from_yaml(name)
    assert cfg.algo in ALGOS


def test_presets_hold_the_authors_settings():
    dec, cen, wh = (Config.from_yaml(n) for n in ("boxpushing_dec", "boxpushing_cen",
                                                   "warehouse_cen"))
    assert (dec.lr, dec.gamma, dec.batch_size, dec.trace_len, dec.train_every) == \
        (1e-3, 0.95, 32, 4, 5)
    assert (dec.hysteresis_start, dec.hysteresis_end, dec.eps_decay_episodes) == (0.2, 0.4, 4000)
    assert (dec.target_update_every, dec.episodes, dec.horizon) == (5000, 20000, 60)
    assert (cen.gamma, cen.batch_size, cen.trace_len, cen.train_every, cen.horizon) == \
        (0.98, 128, 15, 15, 100)
    assert cen.hysteresis_start == cen.hysteresis_end == 1.0
    assert (wh.lr, wh.gamma, wh.batch_size, wh.trace_len, wh.eps_decay_episodes) == \
        (6e-4, 1.0, 16, 0, 6000)
    assert (wh.mlp_sizes, wh.rnn_hidden, wh.episodes) == ((64, 64), 128, 40000)
    assert Config.from_yaml("warehouse_dec").rnn_hidden == 64  # half the centralized size
    assert not wh.bootstrap_truncation  # the horizon ends the gamma-1 task
    # issue 13: the reference's horizon-as-terminal, hysteresis form and replay size;
    # one recurrent-state rule for traces everywhere (stored while acting)
    for name in ("boxpushing_dec", "boxpushing_cen", "boxpushing_primitive",
                 "capturetarget_dec"):
        p = Config.from_yaml(name)
        assert not p.bootstrap_truncation and p.replay_capacity == 100_000, name
    # the one exception: the authors'-code learner, kept to explain the paper's figures
    authors = Config.from_yaml("boxpushing_dec_authors")
    assert (authors.trace_state, authors.replay_capacity, authors.mlp_sizes) == (
        "reference", 47000, (32, 64))
    assert authors.eval_reset_state and len(authors.authors_rules) == 4
    assert authors.replace(trace_state="stored", authors_rules=(), eval_reset_state=False,
                           replay_capacity=100_000, mlp_sizes=(32, 32)) == dec
    for name in preset_names():
        p = Config.from_yaml(name)
        assert p.trace_state == ("reference" if name == "boxpushing_dec_authors" else
                                 "stored") and p.hysteresis_form == "scaled_td", name
        if p.algo.startswith("cen"):
            assert p.hysteresis_schedule == (1.0, 1.0), name


def test_hysteresis_defaults_per_algorithm():
    """Left out, the hysteresis ramp is the algorithm's: 0.2 -> 0.4 for Dec, none for Cen
    (also when a Dec config is turned into a Cen one)."""
    assert Config().hysteresis_schedule == (0.2, 0.4)
    assert Config(algo="cen-ddrqn").hysteresis_schedule == (1.0, 1.0)
    assert Config().replace(algo="cen-ddrqn-uncond").hysteresis_schedule == (1.0, 1.0)
    assert Config(algo="cen-ddrqn", hysteresis_start=0.5).hysteresis_schedule == (0.5, 1.0)
    assert (Config().trace_state, Config().burn_in, Config().hysteresis_form) == (
        "stored", 0, "scaled_td")


def test_env_kwargs_and_action_kind():
    cfg = Config(grid_size=6, horizon=60, env_options={"foo": 1})
    assert cfg.env_kwargs() == {"backend": "abstract", "actions": "macro", "grid_size": 6,
                                "horizon": 60, "foo": 1}
    prim = cfg.replace(algo="dec-hdrqn", grid_size=None, horizon=None, env_options={})
    assert prim.env_kwargs() == {"backend": "abstract", "actions": "primitive"}


@pytest.mark.parametrize("changes, field", [
    ({"algo": "qmix"}, "algo"),
    ({"backend": "bullet"}, "backend"),
    ({"rnn_type": "transformer"}, "rnn_type"),
    ({"lr": "fast"}, "lr"),
    ({"episodes": 1.5}, "episodes"),
    ({"episodes": True}, "episodes"),
    ({"episodes": 0}, "episodes"),
    ({"grid_size": "ten"}, "grid_size"),
    ({"mlp_sizes": ["a"]}, "mlp_sizes"),
    ({"mlp_sizes": []}, "mlp_sizes"),
    ({"env_options": 3}, "env_options"),
    ({"env_options": {"grid_size": 5}}, "grid_size"),
    ({"gamma": 1.5}, "gamma"),
    ({"eps_end": -0.1}, "eps_end"),
    ({"seed": -1}, "seed"),
    ({"trace_state": "burnin"}, "trace_state='burnin'.*'stored', 'zero', 'memoryless'"),
    ({"burn_in": -1}, "burn_in"),
    ({"trace_state": "memoryless", "burn_in": 2}, "burn_in=2.*memoryless"),
    ({"hysteresis_form": "squared"}, "hysteresis_form='squared'.*scaled_td"),
    ({"hysteresis_start": 1.5}, "hysteresis_start"),
])
def test_bad_values_name_the_field(changes, field):
    with pytest.raises(ValueError, match=field):
        Config(**{**Config().to_dict(), **changes})


def test_int_is_accepted_for_float_fields():
    cfg = Config(lr=1, gamma=1)
    assert isinstance(cfg.lr, float) and cfg.gamma == 1.0


def test_unknown_fields_are_rejected(tmp_path):
    with pytest.raises(ValueError, match="learning_rate"):
        Config.from_dict({"learning_rate": 0.1})
    with pytest.raises(ValueError, match="learning_rate"):
        Config().replace(learning_rate=0.1)
    bad = tmp_path / "bad.yaml"
    bad.write_text("algo: dec-hddrqn\nbatchsize: 32\n")
    with pytest.raises(ValueError, match="batchsize"):
        Config.from_yaml(bad)
    bad.write_text("algo: [unclosed\n")
    with pytest.raises(ValueError, match="not valid YAML"):
        Config.from_yaml(bad)
    bad.write_text("- a\n- b\n")
    with pytest.raises(ValueError, match="mapping"):
        Config.from_yaml(bad)
    with pytest.raises(FileNotFoundError, match="quick"):
        Config.from_yaml("no_such_preset")


def test_overrides_parse_values_as_yaml():
    cfg = Config().with_overrides(["lr=5e-4", "mlp_sizes=[64, 64]", "grid_size=null",
                                   "env_options.turtlebot_speed=0.8", "algo=cen-ddrqn",
                                   "episodes=12"])
    assert cfg.lr == 5e-4 and cfg.mlp_sizes == (64, 64) and cfg.grid_size is None
    assert cfg.env_options == {"turtlebot_speed": 0.8}
    assert cfg.algo == "cen-ddrqn" and cfg.episodes == 12
    assert Config().with_overrides(["env_options={a: 1}", "env_options.b=2"]).env_options == \
        {"a": 1, "b": 2}
    assert parse_override("env=WarehouseToolDelivery-v0") == ("env", "WarehouseToolDelivery-v0")


@pytest.mark.parametrize("item, field", [
    ("lr", "key=value"),
    ("foo=1", "foo"),
    ("lr.x=1", "lr.x"),
    ("lr=abc", "lr"),
    ("algo=cen", "algo"),
    ("episodes=ten", "episodes"),
])
def test_bad_overrides_name_the_field(item, field):
    with pytest.raises(ValueError, match=field):
        Config().with_overrides([item])


def test_field_list_covers_the_interface():
    required = {"env", "backend", "grid_size", "env_options", "algo", "episodes", "seed",
                "gamma", "lr", "batch_size", "trace_len", "replay_capacity", "train_every",
                "target_update_every", "eps_start", "eps_end", "eps_decay_episodes",
                "hysteresis_start", "hysteresis_end", "mlp_sizes", "rnn_hidden", "rnn_type",
                "grad_clip", "eval_every", "eval_episodes", "checkpoint_every", "horizon",
                "torch_threads", "device", "head_size", "trace_state", "burn_in",
                "hysteresis_form"}
    assert required <= set(field_names())
