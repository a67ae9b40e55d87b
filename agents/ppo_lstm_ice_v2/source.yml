manifest: agents/baselines.yml
baseline: ice_v2_lstm
label: RecurrentPPO, LSTM, GimBallIce-v2
seed: 2
run_hash: be0418f98d7a9ccf2cb5a7a9f69d371b4ca698958f524c2db0226d465bee4568
train_hash: 03dc678e5eb996595fe5025270cabc97d1f81699817c31bcab171a130f230e65
commit: 63d4f30212d0f02eaabd49d82c23ea78d341f856
record: benchmarks/results/baselines/ice_v2_lstm/s2-be0418f98d7a
candidate_seeds:
- 1
- 2
seeds_left_out:
  0: its run folder (the model) is not here; its record was made with mujoco 4.1.0
    (here 4.2.0)
