# Cen-DDRQN with Mac-JERTs and conditional target prediction on Box Pushing 10x10: the
# authors' centralized settings: Adam 1e-3, gamma 0.98, 128 traces of 15 ticks, train
# every 15 ticks, target sync every 5000 ticks, epsilon 1.0 -> 0.1 over 4000 episodes,
# no hysteresis (1.0), 15k episodes, horizon 100. Network: 32-neuron MLPs and an LSTM of
# 64 (the paper uses 64-neuron MLPs only above 10x10: set mlp_sizes=[64,64] there).
# The paper's learner rules (issue 13): horizon as terminal (bootstrap_truncation false),
# hysteresis in the reference form max(h*delta, delta)^2 (negative TD errors weigh h^2),
# traces from the recurrent state stored while acting (trace_state stored), replay in
# ticks.
# Measured on the reference dynamics (learning_bp10_stored.json): seeds 0, 1, 2 reach
# 95% of the optimum (77.32) at episodes 710, 250, 1060 (51, 15, 64 s wall on 2 shared
# cores) and hold it for the next 100 episodes.
env: BoxPushing-v0
backend: abstract
grid_size: 10
horizon: 100
algo: cen-ddrqn
episodes: 15000
gamma: 0.98
bootstrap_truncation: false
lr: 0.001
batch_size: 128
trace_len: 15
trace_state: stored
burn_in: 0
replay_capacity: 100000
train_every: 15
target_update_every: 5000
eps_start: 1.0
eps_end: 0.1
eps_decay_episodes: 4000
hysteresis_start: 1.0
hysteresis_end: 1.0
hysteresis_form: scaled_td
mlp_sizes: [32, 32]
rnn_hidden: 64
rnn_type: lstm
head_size: 32
eval_every: 10
eval_episodes: 1
checkpoint_every: 1000
