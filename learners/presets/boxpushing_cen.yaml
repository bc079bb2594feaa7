# Cen-DDRQN with Mac-JERTs and conditional target prediction on Box Pushing 10x10: the
# authors' centralized settings: Adam 1e-3, gamma 0.98, 128 traces of 15 ticks, train
# every 15 ticks, target sync every 5000 ticks, epsilon 1.0 -> 0.1 over 4000 episodes,
# no hysteresis (1.0), 15k episodes, horizon 100. Network: 32-neuron MLPs and an LSTM of
# 64 (the paper uses 64-neuron MLPs only above 10x10: set mlp_sizes=[64,64] there).
# Measured here (eval.bench.learning, abstract 10x10): the benchmark trains on whole
# episodes (`--set trace_len=0 --set batch_size=16`), which keeps the recurrent state the
# same in training and acting; 3 of 3 seeds then reach the optimum in 15-52 s
# (docs/results/learning_abstract_boxpushing10.json).
# Issue 13: as the reference: horizon as terminal (bootstrap_truncation false),
# hysteresis max(h*delta, delta)^2 (negative TD errors weigh h^2), replay of 100k
# ticks; traces start from the recurrent state stored while acting (trace_state
# stored), so training computes the Q-values that acting used (the reference's
# zero state: trace_state=zero). Figures above were measured before this change.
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
