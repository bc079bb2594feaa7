"""BenchMARL (issue 30): MAPPO and QMIX run a few iterations on abstract Box Pushing and
on the Warehouse (one group of three padded agents) through
:func:`macmujoco.integrations.get_task` and log; continuous-action algorithms are refused
with the reason. Skipped only where BenchMARL is not installed."""

from __future__ import annotations

import importlib.util
import warnings

import pytest

pytestmark = pytest.mark.skipif(importlib.util.find_spec("benchmarl") is None,
                                reason="benchmarl is not installed")


def _config(folder):
    from benchmarl.experiment import ExperimentConfig

    cfg = ExperimentConfig.get_from_yaml()
    cfg.max_n_iters = 2
    cfg.on_policy_collected_frames_per_batch = cfg.off_policy_collected_frames_per_batch = 80
    cfg.on_policy_n_envs_per_worker = cfg.off_policy_n_envs_per_worker = 4
    cfg.on_policy_minibatch_size = 40
    cfg.on_policy_n_minibatch_iters = 1
    cfg.off_policy_train_batch_size = 32
    cfg.off_policy_n_optimizer_steps = 2
    cfg.off_policy_init_random_frames = 0
    cfg.evaluation = True
    cfg.evaluation_interval = 80
    cfg.evaluation_episodes = 2
    cfg.loggers = ["csv"]
    cfg.save_folder = str(folder)
    cfg.checkpoint_interval = 0
    cfg.render = False
    cfg.sampling_device = cfg.train_device = "cpu"
    return cfg


@pytest.mark.parametrize("algorithm", ["mappo", "qmix"])
@pytest.mark.parametrize("env_id, options", [
    ("BoxPushing-v0", {"grid_size": 6, "horizon": 20}),
    ("WarehouseToolDelivery-v0", {"horizon": 20}),
])
def test_a_few_iterations_run_and_log(algorithm, env_id, options, tmp_path):
    from benchmarl.algorithms import MappoConfig, QmixConfig
    from benchmarl.experiment import Experiment
    from benchmarl.models.mlp import MlpConfig

    from macmujoco.integrations import get_task

    algo = {"mappo": MappoConfig, "qmix": QmixConfig}[algorithm].get_from_yaml()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        exp = Experiment(task=get_task(env_id, **options), algorithm_config=algo,
                         model_config=MlpConfig.get_from_yaml(),
                         critic_model_config=MlpConfig.get_from_yaml(), seed=0,
                         config=_config(tmp_path))
        assert exp.group_map == {"agents": exp.test_env.base_env.agent_names}
        exp.run()
    assert exp.n_iters_performed == 2 and exp.total_frames == 160
    logged = {p.name for p in tmp_path.rglob("*.csv")}
    assert "collection_agents_reward_episode_reward_mean.csv" in logged, sorted(logged)
    assert "collection_info_decision_fraction.csv" in logged
    assert any(n.startswith("eval_") for n in logged)


def test_a_continuous_action_algorithm_is_refused_with_the_reason(tmp_path):
    from benchmarl.algorithms import MaddpgConfig
    from benchmarl.experiment import Experiment
    from benchmarl.models.mlp import MlpConfig

    from macmujoco.integrations import get_task

    with pytest.raises(ValueError, match="discrete actions only"):
        Experiment(task=get_task("BoxPushing-v0", grid_size=6),
                   algorithm_config=MaddpgConfig.get_from_yaml(),
                   model_config=MlpConfig.get_from_yaml(),
                   critic_model_config=MlpConfig.get_from_yaml(), seed=0,
                   config=_config(tmp_path))
    with pytest.raises(ValueError, match="discrete actions only.*MAPPO"):
        get_task("BoxPushing-v0").get_env_fun(2, True, 0, "cpu")


def test_get_task_names_a_bad_request():
    from macmujoco.integrations import get_task

    with pytest.raises(ValueError, match="unknown domain 'Nope-v0'; available"):
        get_task("Nope-v0")
