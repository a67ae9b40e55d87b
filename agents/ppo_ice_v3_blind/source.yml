manifest: agents/baselines.yml
baseline: ice_v3_blind
label: PPO, blind MLP, GimBallIce-v3, from the fast task's run
seed: 2
run_hash: f4ef9e117289f5ccd31d5caac58ad4ca994f027d1addecf71b91f2de13b47b5a
train_hash: f8258c49fb98085821145fe04a7a4281860ce1c1d1cc750d86eca5305ff31215
commit: b291f814f46465a29e77d7dbaca129506890a79a+dirty
record: benchmarks/results/baselines/ice_v3_blind/s2-f4ef9e117289
candidate_seeds:
- 2
seeds_left_out:
  0: its run folder (the model) is not here
  1: its run folder (the model) is not here
