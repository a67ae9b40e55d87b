manifest: agents/baselines.yml
baseline: fast_v2_told
label: PPO told μ, GimBallFast-v2
seed: 2
run_hash: e5a48a523dde10b9fa7df2ac5c255a2a4a8857bc0bde51a201e5eaf9c7accb35
train_hash: 3622518d5b85c0604c372f96411e5a245aca0b4715cf4e0668a16d55b71052b3
commit: 860840a41116abfbcd61d0f20a4c4887a379e1c8
record: benchmarks/results/baselines/fast_v2_told/s2-e5a48a523dde
candidate_seeds:
- 2
seeds_left_out:
  0: its run folder (the model) is not here; its record was made with mujoco 4.1.0
    (here 4.2.0)
  1: its run folder (the model) is not here; its record was made with mujoco 4.1.0
    (here 4.2.0)
