# Mac-IAICC on this paper's single-room Warehouse Tool Delivery: a documented starting
# point, not an authors' setting (none exists for this map). Taken from the authors'
# NeurIPS 2022 run scripts for their two-human warehouse map A (ACTOR_CRITIC.md): actor /
# critic learning rates 0.0005 / 0.0005, 4 episodes per update (their 4 environments;
# num_envs 1, 2 or 4 divide it), target critic copied every 32 episodes, 5-step
# returns, epsilon 1.0 -> 0.05 over 10k episodes, gamma 1, GRUs of 32 (actor) and
# 64 (critic) after 32-neuron MLPs. Episodes (40k) and horizon (150) as the ICRA
# single-room runs; the horizon ends the gamma-1 task (bootstrap_truncation false, as
# warehouse_cen). Evaluation as the authors': 10 episodes every 100, the policy sampled
# (eval_return) and greedy (eval_return_greedy).
env: WarehouseToolDelivery-v0
backend: abstract
grid_size: null
horizon: 150
algo: mac-iaicc
episodes: 40000
gamma: 1.0
bootstrap_truncation: false
lr: 0.0005
critic_lr: 0.0005
train_freq: 4
n_step: 5
target_update_episodes: 32
eps_start: 1.0
eps_end: 0.05
eps_decay_episodes: 10000
mlp_sizes: [32, 32]
rnn_type: gru
rnn_hidden: 32
critic_rnn_hidden: 64
head_size: 32
eval_every: 100
eval_episodes: 10
checkpoint_every: 1000
