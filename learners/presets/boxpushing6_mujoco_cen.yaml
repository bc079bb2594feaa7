# Cen-DDRQN with Mac-JERTs and conditional target prediction on MuJoCo Box Pushing 6x6
# (physics backend), gamma 0.95: the settings of quick.yaml (32 traces of 15 ticks, train
# every 4 ticks, target sync every 500 ticks, epsilon 1.0 -> 0.1 over 1000 episodes) on
# the physics backend. The figure of issue 5 (`python -m eval.bench.learning --backend
# mujoco --grid 6 --target 0.9`) uses this preset. Measured (commit 7cb9340, 2 shared
# cores, 2 runs at once, docs/results/learning_mujoco6.json): seeds 0, 1, 2 first reach
# 90% of the physics scripted optimum (65.60) at episodes 1190, 1100, 160 (212, 196, 43 s
# wall) and end at 65.60 after 1200 episodes (90-100% of the later evaluations >= 90%).
# With epsilon over 1000 episodes (quick.yaml's) seed 0 reached it at episode 70 (16 s)
# but seeds 1, 2 stayed on a small box (14.1) to 1000 / 380 episodes. Exploration is the
# bottleneck: a uniformly random joint policy pushes the big box in 1 of 300 physics
# episodes (5 of 1000 abstract); until one is in the replay nothing learns it.
# With a 2 s decision tick (--set "env_options={decision_tick: 2.0}", optimum 81.0):
# seeds 0, 1 reached 90% at episodes 330, 580 (78, 174 s), seed 2 not in 1200 (small box,
# 16.8); docs/results/learning_mujoco6_cen_tick2.json.
# Issue 13: traces start from the recurrent state stored while acting (trace_state
# stored), hysteresis in the reference form max(h*delta, delta)^2 (hysteresis_form
# scaled_td), replay_capacity in ticks; figures above measured before that change.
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
