# Dec-HDDRQN on the MuJoCo Warehouse (physics backend): warehouse_dec's settings with a
# schedule that fits physics speed: 1200 episodes, epsilon 1.0 -> 0.1 over 800 episodes.
# Its earlier figures (14/5-value observations, old learners) were deleted; not
# re-measured yet.
# Issue 13: hysteresis in the reference form max(h*delta, delta)^2; whole episodes
# (trace_len 0): every trace starts at its episode's start, as acting does.
env: WarehouseToolDelivery-v0
backend: mujoco
grid_size: null
horizon: 150
algo: dec-hddrqn
episodes: 1200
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
hysteresis_start: 0.2
hysteresis_end: 0.4
hysteresis_form: scaled_td
mlp_sizes: [32, 32]
rnn_hidden: 64
rnn_type: lstm
head_size: 32
eval_every: 10
eval_episodes: 1
checkpoint_every: 50
