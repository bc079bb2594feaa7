# The authors'-code Dec-HDDRQN on Box Pushing 10x10 (kept only to explain the paper's
# figures; the paper's equations, boxpushing_dec.yaml, stay the default). Every rule of
# the reference learner that ../shared/AUTHORS_DEC_LEARNER.md ranks as able to change
# learning, on top of the authors' README command (gamma 0.95, horizon 60 as terminal,
# 32 x 4 traces, train every 5 ticks, target sync every 5000, epsilon 1 -> 0.1 and
# hysteresis 0.2 -> 0.4 over 4000 episodes, no --h_explore):
#   trace_state reference   exploring decisions from the zero state (the authors'
#                           rollouts never carry the state), zero-state traces, the
#                           greedy evaluation carrying the state (section 8, "A's env
#                           wrapper");
#   authors_rules           next_state_from_zero (1), undiscounted_macro_reward (2),
#                           drop_unfinished (3), xavier_init (5);
#   replay_capacity 47000   the authors' 50000 traces of 4 ticks in ticks (4);
#   mlp_sizes [32, 64]      fc1 5 -> 32, fc2 32 -> 64 (5).
# eval_reset_state adds the evaluation of the same networks with the state reset at every
# decision (eval_return_reset), the way the authors' training rollouts act.
# Left out as negligible (section 6-8): training from the second episode, no update when
# an agent keeps no trace, per-trace eviction, epsilon exactly 1 before the first update,
# the RNG streams.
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
trace_state: reference
authors_rules: [next_state_from_zero, undiscounted_macro_reward, drop_unfinished, xavier_init]
burn_in: 0
replay_capacity: 47000
train_every: 5
target_update_every: 5000
eps_start: 1.0
eps_end: 0.1
eps_decay_episodes: 4000
hysteresis_start: 0.2
hysteresis_end: 0.4
hysteresis_form: scaled_td
mlp_sizes: [32, 64]
rnn_hidden: 64
rnn_type: lstm
head_size: 32
eval_every: 10
eval_episodes: 1
eval_reset_state: true
checkpoint_every: 1000
