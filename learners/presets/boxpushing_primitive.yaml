# Dec-HDRQN with CERTs (primitive actions: Move_forward, Turn_left, Turn_right, Stay) on
# Box Pushing 10x10: the same settings as boxpushing_dec, for the paper's MA-vs-PA claim.
# The paper's learner rules (issue 13): horizon as terminal (bootstrap_truncation false),
# hysteresis in the reference form max(h*delta, delta)^2 (negative TD errors weigh h^2),
# traces from the recurrent state stored while acting (trace_state stored), replay in
# ticks.
env: BoxPushing-v0
backend: abstract
grid_size: 10
horizon: 60
algo: dec-hdrqn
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
