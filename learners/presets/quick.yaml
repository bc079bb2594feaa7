# The README's main job (`macmujoco train` with no arguments): Cen-DDRQN with Mac-JERTs
# and conditional target prediction on the abstract Box Pushing 6x6 grid, a few minutes
# on 2 cores; the final greedy episode is rendered in MuJoCo physics (video_backend), where
# the same policy runs unchanged (same agents, observations and macro-actions).
# Measured (learners at commit 7410af6, 2 shared cores): seeds 0, 1, 2, 3 first reach 95%
# of the scripted optimum (81.0 at gamma 0.95) at episodes 560, 110, 110, 650 and end at
# 81.0, 80.7, 80.7, 81.0; about 45 s of training (44 s CPU) plus the MuJoCo video.
# Issue 13: traces start from the recurrent state stored while acting (trace_state
# stored), hysteresis in the reference form max(h*delta, delta)^2 (hysteresis_form
# scaled_td), replay_capacity in ticks; figures above measured before that change.
env: BoxPushing-v0
backend: abstract
grid_size: 6
horizon: 60
algo: cen-ddrqn
episodes: 1500
gamma: 0.95
bootstrap_truncation: false
lr: 0.001
batch_size: 32
trace_len: 15
trace_state: stored
burn_in: 0
replay_capacity: 50000
train_every: 4
target_update_every: 500
eps_start: 1.0
eps_end: 0.1
eps_decay_episodes: 1000
hysteresis_start: 1.0
hysteresis_end: 1.0
mlp_sizes: [32, 32]
rnn_hidden: 64
rnn_type: lstm
head_size: 32
eval_every: 10
eval_episodes: 1
checkpoint_every: 250
video_backend: mujoco
