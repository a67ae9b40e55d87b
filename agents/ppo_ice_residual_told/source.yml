manifest: agents/baselines.yml
baseline: ice_v2_residual_told
label: residual PPO over the model-based controller, told μ, GimBallIce-v2
seed: 1
run_hash: 00b1b24309a9977b70cdd34d17d9e5ac4fbc7bdc02640d736cc2ae239f4c7c6c
train_hash: 82fc3f47aa696fdf6f88c605c62772df985acc5935770eaa72531f63bdfd3257
commit: 612133e62022a69ff136aaae6ab17e6edb98a242
record: benchmarks/results/baselines/ice_v2_residual_told/s1-00b1b24309a9
