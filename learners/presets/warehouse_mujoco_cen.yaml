# Cen-DDRQN (conditional) on the MuJoCo Warehouse (physics backend): warehouse_cen's settings with a
# schedule that fits physics speed: 1600 episodes, epsilon 1.0 -> 0.1 over 800 episodes.
# Measured (docs/results/README.md, learning_warehouse_mujoco_cen_k{1,2}.json): 90% of
# the scripted physics return (254) in 3 of 3 seeds, at episodes 1080 / 730 / 550 (1269 /
# 881 / 673 s wall) with the in-process loop, 800 / 910 / 560 (583 / 637 / 403 s) with
# --num-envs 2, each run alone on the idle 2-core machine.
# Issue 13: hysteresis in the reference form max(h*delta, delta)^2; whole episodes
# (trace_len 0): every trace starts at its episode's start, as acting does.
env: WarehouseToolDelivery-v0
backend: mujoco
grid_size: null
horizon: 150
algo: cen-ddrqn
episodes: 1600
gamma: 1.0
# the 150-tick horizon ends the task (gamma 1, no clock in the observations): no
# bootstrap there; bootstrapping it made abstract Cen-DDRQN collapse after ~1400 episodes.
bootstrap_truncation: false
lr: 0.0006
batch_size: 16
trace_len: 0
trace_state: stored
burn_in: 0
replay_capacity: 150000
train_every: 30
target_update_every: 5000
eps_start: 1.0
eps_end: 0.1
eps_decay_episodes: 800
hysteresis_start: 1.0
hysteresis_end: 1.0
hysteresis_form: scaled_td
mlp_sizes: [64, 64]
rnn_hidden: 128
rnn_type: lstm
head_size: 64
eval_every: 10
eval_episodes: 1
checkpoint_every: 50
