manifest: agents/baselines.yml
baseline: fast_v2_floor_ahead_mild
label: PPO, floor ahead, trained on mild robots, GimBallFast-v2
seed: 2
run_hash: aa4bae312ce10274969ea137423541855c1e5ae500eff9b72fc55864149f941a
train_hash: 91dedae8422a2cfe56b7e641803fbf6e0ba00ac7d5a076ee320067c0b0397669
commit: 20a42dd3443bea1b5faedf04254ab9a5474e8609
record: benchmarks/results/baselines/fast_v2_floor_ahead_mild/s2-aa4bae312ce1
