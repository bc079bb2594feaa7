# Dec-HDDRQN with Mac-CERTs on MuJoCo Box Pushing 6x6 with a 2 s decision tick, the
# clock at which the physics macro-actions last about as many ticks as the abstract
# grid's (scripted optimum: 5 ticks, return 81.0; at the 1 s default 9 ticks, 65.60).
# Settings from the exploration statistics (python -m eval.bench.exploration): 3000
# episodes of pure exploration (to collect joint pushes), then epsilon 1.0 -> 0.1 over
# 2000, and a constant hysteresis of 0.05 (chosen for the former h * delta^2 form; under
# the reference form negative errors weigh 0.05^2).
# The paper's learner rules (issue 13): horizon as terminal (bootstrap_truncation false),
# hysteresis in the reference form max(h*delta, delta)^2 (negative TD errors weigh h^2),
# traces from the recurrent state stored while acting (trace_state stored), replay in
# ticks.
# Its earlier figures (old learners) were deleted; not re-measured yet.
env: BoxPushing-v0
backend: mujoco
grid_size: 6
env_options: {decision_tick: 2.0}
horizon: 60
algo: dec-hddrqn
episodes: 6000
gamma: 0.95
bootstrap_truncation: false
lr: 0.001
batch_size: 32
trace_len: 4
trace_state: stored
burn_in: 0
replay_capacity: 300000
train_every: 5
target_update_every: 500
eps_start: 1.0
eps_end: 0.1
eps_hold_episodes: 3000
eps_decay_episodes: 2000
hysteresis_start: 0.05
hysteresis_end: 0.05
mlp_sizes: [32, 32]
rnn_hidden: 64
rnn_type: lstm
head_size: 32
eval_every: 10
eval_episodes: 1
checkpoint_every: 500
