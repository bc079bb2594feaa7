# Dec-HDDRQN with Mac-CERTs on MuJoCo Box Pushing 6x6 (physics backend, 1 s decision
# tick), gamma 0.95: the authors' decentralized settings (32 traces of 4 ticks, train
# every 5 ticks, hysteresis 0.2 -> 0.4) with a shorter schedule for the small grid: target
# sync every 500 ticks, epsilon 1.0 -> 0.1 (and the hysteresis ramp) over 3000 episodes.
# The paper's learner rules (issue 13): horizon as terminal (bootstrap_truncation false),
# hysteresis in the reference form max(h*delta, delta)^2 (negative TD errors weigh h^2),
# traces from the recurrent state stored while acting (trace_state stored), replay in
# ticks.
# Measured from scratch after issue 15's physics changes (learning_mujoco6_dec.json, 3
# seeds, 2 at a time on 2 cores): seed 2 first reaches 90% of the physics optimum
# (65.60) at episode 2130 (491 s) and holds it in 50% of the next 10 evaluations; seeds 0
# and 1 do not in 4000 episodes (best 14.95, 14.10: small boxes).
# With --set trace_state=memoryless seeds 1 and 2 reach it (episodes 1200, 1260) and seed 0
# does not, but none holds it (learning_mujoco6_dec_memoryless_s{0,12}.json).
# With whole episodes (--set trace_len=0 --set batch_size=16) seeds 0 and 1 reach it
# (episodes 910, 1710; held 20% and 0%) and seed 2 does not (best 53.06):
# learning_mujoco6_dec_whole.json.
# With the abstract 10x10 grid's hysteresis 0.1 -> 0.2 it reaches it in 0 of 3 seeds (the
# robots Stay): learning_mujoco6_dec_h01.json.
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
