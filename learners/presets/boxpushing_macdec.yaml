# MacDec-DDRQN on Box Pushing 10x10: the authors' ICRA 2020 run script
# (ACTOR_CRITIC.md, "Settings in the authors' run scripts"): Adam 1e-3, gamma 0.98,
# 128 traces of 15 ticks, train every 15 ticks, targets every 5000 ticks, epsilon
# 1.0 -> 0.1 over 4000 episodes, 15k episodes, horizon 100, a replay of 80k ticks, GRUs of
# 32 (decentralised) and 64 (centralised) after 32-neuron MLPs, h = 1 (no hysteresis),
# exploring with the centralised Q's conditional argmax. Macro rewards discounted inside
# the macro-action and gamma^tau (the ICRA code's single gamma is not followed).
# As the CoRL presets (issue 13): the horizon ends the task (bootstrap_truncation false),
# traces from the recurrent states stored while acting.
env: BoxPushing-v0
backend: abstract
grid_size: 10
horizon: 100
algo: macdec-ddrqn
episodes: 15000
gamma: 0.98
bootstrap_truncation: false
lr: 0.001
batch_size: 128
trace_len: 15
trace_state: stored
replay_capacity: 80000
train_every: 15
target_update_every: 5000
eps_start: 1.0
eps_end: 0.1
eps_decay_episodes: 4000
hysteresis_start: 1.0
hysteresis_end: 1.0
hysteresis_form: scaled_td
mlp_sizes: [32, 32]
rnn_type: gru
rnn_hidden: 32
cen_rnn_hidden: 64
cen_explore: true
head_size: 32
eval_every: 100
eval_episodes: 1
checkpoint_every: 1000
