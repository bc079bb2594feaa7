# Dec-HDDRQN with Mac-CERTs on MuJoCo Box Pushing 6x6 (physics backend), gamma 0.95: the
# authors' decentralized settings (32 traces of 4 ticks, train every 5 ticks, hysteresis
# 0.2 -> 0.4) with a shorter schedule for the small grid: target sync every 500 ticks,
# epsilon 1.0 -> 0.1 (and the hysteresis ramp) over 3000 episodes. On ABSTRACT 6x6 with
# epsilon over 2000 episodes this reached 90% of the optimum (81.0) for seeds 0, 1, 2 at
# episodes 910, 1090, 350 (40, 28, 11 s); over 1000 episodes: 1 of 3 seeds (the others
# settle on a small box, 17.8); whole episodes (16 per batch): seed 0 failed in 2000.
# NOT reached on MuJoCo (commit 7cb9340, docs/results/learning_mujoco6.json and
# _dec3000.json): seeds 0, 1, 2 best greedy 12.5, 14.1, 14.1 of 65.60 in 3000 episodes
# (335-527 s each); epsilon over 2000 (1148 episodes) or 20000 (seeds 0, 1: 1060, 1339
# episodes) did not help either. The training episodes held 0-1 big-box pushes in 3000
# episodes (random joint policy: 1 in 300 physics episodes), so Dec never sees the
# joint push it would have to learn: an exploration problem, open. Epsilon over 10000
# episodes (5000 trained, 1299 s): 3 big-box pushes in 5000 training episodes, best 14.1
# (docs/results/learning_mujoco6_dec_eps10000.json). Measured cause: with random
# macro-actions both robots stand ready below the big box in 0.17 decision ticks per
# physics episode against 0.87 on the abstract grid (macro-action durations vary in
# physics, 4-9 ticks, so arrivals rarely coincide); when both do push together the box
# moves in 28 of 33 cases. The abstract-trained weights (init_from) score the physics
# optimum unchanged (3/3 seeds, transfer_boxpushing6_dec_abstract_to_mujoco.json), but
# training them on in physics at epsilon 0.1 loses it (held 7%-100% of evaluations).
# 3000 episodes of pure exploration first (eps_hold_episodes 3000, then epsilon over
# 2000, replay 300k ticks), seeds 0 and 1: 3 big-box pushes in 6000 episodes each, best
# 14.1 (953 s / 979 s; learning_mujoco6_dec_hold3000.json).
# Why (python -m eval.bench.exploration, exploration_boxpushing6.json): a random robot's
# push at the big box is joined by its teammate in 0.5% of pushes here, against 1.7% on
# the abstract grid, so a hysteretic learner values that push above a small box only
# while its hysteresis factor stays below ~15 p / (1 - p) = 0.07 (the 0.2 -> 0.4 ramp
# is above it). A constant 0.05 with 4000 exploration episodes first (then epsilon over
# 2000, 7000 episodes, 1026 s): 5 big-box pushes, best 6.7, not reached either
# (learning_mujoco6_dec_b05_hold4000.json): too few joint pushes to learn from. With a
# 2 s decision tick they are 2.3x as frequent: preset boxpushing6_mujoco_dec_tick2.
# Issue 13: traces start from the recurrent state stored while acting (trace_state
# stored), hysteresis in the reference form max(h*delta, delta)^2 (hysteresis_form
# scaled_td), replay_capacity in ticks; figures above measured before that change.
env: BoxPushing-v0
backend: mujoco
grid_size: 6
horizon: 60
algo: dec-hddrqn
episodes: 2000
gamma: 0.95
bootstrap_truncation: false
lr: 0.001
batch_size: 32
trace_len: 4
trace_state: stored
burn_in: 0
replay_capacity: 100000
train_every: 5
target_update_every: 500
eps_start: 1.0
eps_end: 0.1
eps_decay_episodes: 3000
hysteresis_start: 0.2
hysteresis_end: 0.4
mlp_sizes: [32, 32]
rnn_hidden: 64
rnn_type: lstm
head_size: 32
eval_every: 10
eval_episodes: 1
checkpoint_every: 250
