# Dec-HDDRQN with Mac-CERTs on Box Pushing 10x10: the authors' decentralized settings
# (DOMAINS.md, "Learner settings"): Adam 1e-3, gamma 0.95, 32 traces of 4 ticks, train
# every 5 ticks, target sync every 5000 ticks, epsilon 1.0 -> 0.1 and hysteresis
# 0.2 -> 0.4 over 4000 episodes, 20k episodes, horizon 60, LSTM of 64 (authors' command).
# Measured here (eval.bench.learning, abstract 10x10): with these short traces the
# recurrent state starts at zero mid-episode, which acting never does, and Dec-HDDRQN
# stayed far below the optimum; whole-episode batches learn: add
# `--set trace_len=0 --set batch_size=16` (docs/results/learning_abstract_boxpushing10.json).
# Issue 13: as the reference: horizon as terminal (bootstrap_truncation false),
# hysteresis max(h*delta, delta)^2 (negative TD errors weigh h^2), replay of 100k
# ticks; traces start from the recurrent state stored while acting (trace_state
# stored), so training computes the Q-values that acting used (the reference's
# zero state: trace_state=zero). Figures above were measured before this change.
env: BoxPushing-v0
backend: abstract
grid_size: 10
horizon: 60
algo: dec-hddrqn
episodes: 20000
gamma: 0.95
bootstrap_truncation: false
lr: 0.001
batch_size: 32
trace_len: 4
trace_state: stored
burn_in: 0
replay_capacity: 100000
train_every: 5
target_update_every: 5000
eps_start: 1.0
eps_end: 0.1
eps_decay_episodes: 4000
hysteresis_start: 0.2
hysteresis_end: 0.4
hysteresis_form: scaled_td
mlp_sizes: [32, 32]
rnn_hidden: 64
rnn_type: lstm
head_size: 32
eval_every: 10
eval_episodes: 1
checkpoint_every: 1000
