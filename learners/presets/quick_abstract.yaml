# The former main job, kept as a preset (`macmujoco train --config quick_abstract`):
# Cen-DDRQN with Mac-JERTs and conditional target prediction on the abstract (reference)
# Box Pushing 6x6 grid, about 2 minutes on 2 cores; the final greedy episode is rendered
# in MuJoCo physics (video_backend), where the same policy runs unchanged (same agents,
# observations and macro-actions).
# The paper's learner rules (issue 13): horizon as terminal (bootstrap_truncation false),
# hysteresis in the reference form max(h*delta, delta)^2 (negative TD errors weigh h^2),
# traces from the recurrent state stored while acting (trace_state stored), replay in
# ticks.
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
