# Dec-HDDRQN with Mac-CERTs on MuJoCo Box Pushing 6x6 with a 2 s decision tick, the
# clock at which the physics macro-actions last as many ticks as the abstract grid's
# (scripted optimum: 5 ticks, return 81.0, as on the abstract 6x6 grid; at the 1 s
# default it takes 9 ticks, 65.60). Settings from the measured exploration statistics
# (python -m eval.bench.exploration): a random robot's push at the big box is joined by
# its teammate in 0.5% of pushes at 1 s, 0.9% at 2 s, 1.7% on the abstract grid
# (1500 random episodes each; joint pushes per episode 0.002, 0.005, 0.010); a
# hysteretic learner prefers the big box to a small box only while its hysteresis factor
# is below about 15 p / (1 - p) (0.07 at 1 s, 0.14 at 2 s, 0.26 abstract, where the
# authors' 0.2 -> 0.4 works). Hence: 3000 episodes of pure exploration (to collect
# joint pushes), then epsilon 1.0 -> 0.1 over 2000, and a constant hysteresis of 0.05.
# Measured (docs/results/learning_mujoco6_dec_tick2.json, 3 seeds sharing 2 cores):
# 90% of the optimum first reached at episode 2660 (seed 1, 840 s) and 4530 (seed 2,
# 1305 s); seed 0 not in 6000 (best 16.8: 4 joint pushes in training, against 880 and
# 800 for the others). Median 4530 episodes. Final policies, 20 greedy episodes: 81.0,
# 81.0 (seed 0: 8.2); the same physics-trained weights on the abstract grid: 81.0, 81.0.
# With the authors' 0.2 -> 0.4 hysteresis ramp instead, a seed that had found the
# optimum during the exploration episodes lost it again as the factor rose.
# Issue 13: traces start from the recurrent state stored while acting (trace_state
# stored), hysteresis in the reference form max(h*delta, delta)^2 (hysteresis_form
# scaled_td), replay_capacity in ticks; figures above measured before that change.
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
