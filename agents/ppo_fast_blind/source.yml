manifest: agents/baselines.yml
baseline: fast_v2_blind
label: PPO, blind MLP, GimBallFast-v2
seed: 2
run_hash: d82d8054327352d7fd58c947aad9d30da5f7928b29cc723285269315a994506c
train_hash: a5bf876fedf851b1f06ad4301e78b0cfc8d351ac434150dacfbef40110261759
commit: 860840a41116abfbcd61d0f20a4c4887a379e1c8
record: benchmarks/results/baselines/fast_v2_blind/s2-d82d80543273
candidate_seeds:
- 2
seeds_left_out:
  0: its run folder (the model) is not here; its record was made with mujoco 4.1.0
    (here 4.2.0)
  1: its run folder (the model) is not here; its record was made with mujoco 4.1.0
    (here 4.2.0)
