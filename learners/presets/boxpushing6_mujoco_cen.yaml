# Cen-DDRQN with Mac-JERTs and conditional target prediction on MuJoCo Box Pushing 6x6
# (physics backend), gamma 0.95: the settings of quick.yaml (32 traces of 15 ticks, train
# every 4 ticks, target sync every 500 ticks, epsilon 1.0 -> 0.1 over 1000 episodes) on
# the physics backend; the figure of `python -m eval.bench.learning --backend mujoco
# --grid 6 --target 0.9` uses this preset. Exploration is the bottleneck: until a random
# joint push of the big box is in the replay nothing learns it.
# The paper's learner rules (issue 13): horizon as terminal (bootstrap_truncation false),
# hysteresis in the reference form max(h*delta, delta)^2 (negative TD errors weigh h^2),
# traces from the recurrent state stored while acting (trace_state stored), replay in
# ticks.
# Measured from scratch after issue 15's physics changes (docs/results/README.md,
# learning_mujoco6_cen_k{1,2}.json, 3 seeds each, alone on 2 cores): num_envs 1, seed 0
# reaches 90% of the physics optimum (65.60) at episode 310 (60 s), seeds 1 and 2 not in
# 1200 episodes (a small box, 14.10); num_envs 2, seeds 0 and 2 at episodes 610 and 590
# (74 s, 76 s), seed 1 not in 1200.
env: BoxPushing-v0
backend: mujoco
grid_size: 6
horizon: 60
algo: cen-ddrqn
episodes: 1000
gamma: 0.95
bootstrap_truncation: false
lr: 0.001
batch_size: 32
trace_len: 15
trace_state: stored
burn_in: 0
replay_capacity: 50000
train_every: 4
target_update_every: 500
eps_start: 1.0
eps_end: 0.1
eps_decay_episodes: 2000
hysteresis_start: 1.0
hysteresis_end: 1.0
mlp_sizes: [32, 32]
rnn_hidden: 64
rnn_type: lstm
head_size: 32
eval_every: 10
eval_episodes: 1
checkpoint_every: 250
