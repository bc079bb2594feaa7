# Cen-DDRQN (conditional) on Warehouse Tool Delivery: Adam 6e-4, gamma 1.0, 16 whole
# episodes per batch, train every 30 ticks, target sync every 5000 ticks, epsilon
# 1.0 -> 0.1 over 6000 episodes, no hysteresis, 40k episodes, a replay of 1000 whole
# episodes (150 ticks each); 64-neuron MLPs and an LSTM of 128.
# Issue 13: hysteresis in the reference form max(h*delta, delta)^2; whole episodes
# (trace_len 0): every trace starts at its episode's start, as acting does.
env: WarehouseToolDelivery-v0
backend: abstract
grid_size: null
horizon: 150
algo: cen-ddrqn
episodes: 40000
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
eps_decay_episodes: 6000
hysteresis_start: 1.0
hysteresis_end: 1.0
hysteresis_form: scaled_td
mlp_sizes: [64, 64]
rnn_hidden: 128
rnn_type: lstm
head_size: 64
eval_every: 10
eval_episodes: 1
checkpoint_every: 1000
