manifest: agents/baselines.yml
baseline: fast_v2_residual_told
label: residual PPO over the model-based controller, told μ, GimBallFast-v2
seed: 2
run_hash: db5a26a1e53b5a1d64356dc1f1f8ca13fc0411f4076fedfeff3353ad1970f87d
train_hash: d8e45d5674bb12c779ef2f1fc7c707ae19d0ff65eae3637c62eef785eaf108fb
commit: 860840a41116abfbcd61d0f20a4c4887a379e1c8
record: benchmarks/results/baselines/fast_v2_residual_told/s2-db5a26a1e53b
candidate_seeds:
- 2
seeds_left_out:
  0: its run folder (the model) is not here; its record was made with mujoco 4.1.0
    (here 4.2.0)
  1: its run folder (the model) is not here; its record was made with mujoco 4.1.0
    (here 4.2.0)
