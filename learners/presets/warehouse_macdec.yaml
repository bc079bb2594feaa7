# MacDec-DDRQN on this paper's single-room Warehouse Tool Delivery: the authors' ICRA
# 2020 run script (ACTOR_CRITIC.md): Adam 6e-4, gamma 1, 16 whole episodes per batch,
# train every 30 ticks, targets every 5000 ticks, epsilon 1.0 -> 0.1 over 6000 episodes,
# 40k episodes, horizon 150, a replay of 1000 episodes (150 ticks each), GRUs of 64 for
# both networks after 32-neuron MLPs, h = 1, exploring with the centralised Q and the
# carried recurrent state (whole episodes). As warehouse_cen: the horizon ends the
# gamma-1 task (bootstrap_truncation false).
env: WarehouseToolDelivery-v0
backend: abstract
grid_size: null
horizon: 150
algo: macdec-ddrqn
episodes: 40000
gamma: 1.0
bootstrap_truncation: false
lr: 0.0006
batch_size: 16
trace_len: 0
trace_state: stored
replay_capacity: 150000
train_every: 30
target_update_every: 5000
eps_start: 1.0
eps_end: 0.1
eps_decay_episodes: 6000
hysteresis_start: 1.0
hysteresis_end: 1.0
hysteresis_form: scaled_td
mlp_sizes: [32, 32]
rnn_type: gru
rnn_hidden: 64
cen_rnn_hidden: 64
cen_explore: true
head_size: 32
eval_every: 100
eval_episodes: 1
checkpoint_every: 1000
