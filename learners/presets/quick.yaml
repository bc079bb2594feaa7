# The README's main job (`macmujoco train` with no arguments): Cen-DDRQN with Mac-JERTs
# and conditional target prediction trained in MuJoCo physics, Box Pushing 6x6 at the
# 1 s decision tick, with two collector processes (num_envs 2, synchronous rounds: the
# run is reproducible for its seed); the curve's reference is the physics optimum
# (65.60, 9 ticks) and final.mp4 the final greedy episode. The settings of
# boxpushing6_mujoco_cen (32 traces of 15 ticks, train every 4 ticks, target sync every
# 500 ticks, epsilon 1.0 -> 0.1 over 2000 episodes) with the episode budget cut so the
# whole job fits in 5 minutes on 2 cores. `--num-envs K` uses more cores (another K is
# another run). The abstract version of this job is the preset quick_abstract.
# The paper's learner rules (issue 13): horizon as terminal (bootstrap_truncation false),
# hysteresis in the reference form (none for Cen), traces from the recurrent state stored
# while acting (trace_state stored), replay in ticks.
env: BoxPushing-v0
backend: mujoco
grid_size: 6
horizon: 60
algo: cen-ddrqn
episodes: 800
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
eps_decay_episodes: 2000
hysteresis_start: 1.0
hysteresis_end: 1.0
mlp_sizes: [32, 32]
rnn_hidden: 64
rnn_type: lstm
head_size: 32
eval_every: 10
eval_episodes: 1
checkpoint_every: 250
num_envs: 2
