# Dec-HDDRQN with Mac-CERTs on Box Pushing 10x10: the authors' decentralized settings
# (DOMAINS.md, "Learner settings"): Adam 1e-3, gamma 0.95, 32 traces of 4 ticks, train
# every 5 ticks, target sync every 5000 ticks, epsilon 1.0 -> 0.1 and hysteresis
# 0.2 -> 0.4 over 4000 episodes, 20k episodes, horizon 60, LSTM of 64 (authors' command).
# The paper's learner rules (issue 13): horizon as terminal (bootstrap_truncation false),
# hysteresis in the reference form max(h*delta, delta)^2 (negative TD errors weigh h^2),
# traces from the recurrent state stored while acting (trace_state stored), replay in
# ticks.
# Measured on the reference dynamics (docs/results/README.md, "Learning"): with these
# 32 x 4 traces Dec-HDDRQN did not reach 95% of the optimum (53.06) in 20000 episodes
# (3 of 3 seeds stayed on a small box, 13.29), nor with the reference's zero state (2
# seeds, 8000 episodes); with whole episodes (--set trace_len=0 --set batch_size=16) it
# does in 1 of 3 seeds in 8000 episodes and 2 of 3 in 20000 (episodes 1640, 11900):
# learning_bp10_whole.json, learning_bp10_whole_20k.json. With trace_state memoryless (every
# decision from the zero state, acting and training) it reaches the optimum in 3 of 3
# seeds (790-2960 episodes) but does not hold it: learning_bp10_dec_memoryless.json.
# The reference's own rules (trace_state reference) reach it in 0 of 5 runs, up to 20000
# episodes, scored with the state carried or memoryless: reference_rule_bp10*.json.
# With half the hysteresis ramp, 0.1 -> 0.2 (--set hysteresis_start=0.1 --set
# hysteresis_end=0.2; negative errors weigh 0.01 -> 0.04), it reaches the optimum in 3 of
# 3 seeds within 8000 episodes under both rules, and again in 3 of 3 fresh seeds (stored:
# episodes 760-4930; whole: 910-5010), but does not hold it reliably (at 95% in 10-100%
# of the next 10 evaluations): learning_bp10_dec_stored_h01*.json,
# learning_bp10_whole_h01*.json. The preset keeps the authors' ramp.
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
