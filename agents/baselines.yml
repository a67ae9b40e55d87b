# Every baseline the ladder publishes (v2, and v3 as it is trained), and how to rebuild it: python -m agents.baselines run
# (agents/baselines.py describes the keys). A run's record goes to results/<name>/s<seed>-<hash>/,
# its model and checkpoints to runs/<name>/... (ignored by git). The report renders `page` and the
# ladder table in docs/baselines.md from the records alone: python -m agents.baselines report.
results: ../benchmarks/results/baselines
runs: ../runs/baselines
page: ../benchmarks/results/baselines/RESULTS.md
title: "The ladder on the held-out test protocol"
intro: >-
  Rendered by `python -m agents.baselines report` from the records under benchmarks/results/baselines/,
  which `python -m agents.baselines run` writes (agents/baselines.yml names every run; each record's
  run.yml gives its configuration, hash, commit and package versions). Every cell: IQM over the
  training runs [95 % two-level bootstrap interval over runs and their 5 episodes per bucket];
  success under protocol v2 (docs/protocol.md). Each trained run is evaluated at its final model.
  The ladder trains on the v2 tasks: the v1 tasks' reward pays a robot that never moves in full
  (the profile under it is 0 at the start), and the two v1 runs kept here learnt exactly that.
ladder:
  # the README: the v3 ladder (the current tasks); docs/baselines.md: the v2 ladder, the previous version
  - page: ../README.md
    rungs: [oracle_fast_v3, fast_v3_residual_told, fast_v3_floor_ahead, fast_v3_told, fast_v3_lstm, fast_v3_blind,
            oracle_ice_v3, ice_v3_residual_told, ice_v3_floor_ahead, ice_v3_told, ice_v3_lstm, ice_v3_blind]
  - page: ../docs/baselines.md
    rungs: [oracle_fast_v2, fast_v2_residual_told, fast_v2_floor_ahead, fast_v2_told, fast_v2_lstm, fast_v2_stack4,
            fast_v2_blind, oracle_ice_v2, ice_v2_residual_told, ice_v2_floor_ahead, ice_v2_told, ice_v2_lstm,
            ice_v2_stack4, ice_v2_blind, fast_v1_told, fast_v1_blind, default_point, default_patch]
# the results this page folds in, so that it is the one results page: the shipped agents' protocol
# records from before the pipeline, and agents.report's held-out evaluation of every shipped agent
fold:
  protocol_records: ../benchmarks/results/protocol/manifest.yml
  held_out: RESULTS.json
# the hyperparameter searches the protocol page shows (python -m agents.tune NAME; docs/baselines.md)
tuning: [fast_v2_floor_ahead]
baselines:
  # the oracle: the model-based controller planning with the feasible profile (it knows the floor)
  - {name: oracle_fast_v2, label: "oracle (model-based, plans with the profile), GimBallFast-v2", env_id: GimBallFast-v2, controller: model-based, protocol_robots: [nominal, perturbed]}
  - {name: oracle_ice_v2, label: "oracle (model-based, plans with the profile), GimBallIce-v2", env_id: GimBallIce-v2, controller: model-based}
  - {name: oracle_fast_v1, label: "oracle (model-based, plans with the profile), GimBallFast-v1", env_id: GimBallFast-v1, controller: model-based}
  - {name: oracle_ice_v1, label: "oracle (model-based, plans with the profile), GimBallIce-v1", env_id: GimBallIce-v1, controller: model-based}
  # the v3 tasks: the reward whose return is the score, the physics at 50/12 ms (docs/protocol.md)
  - {name: oracle_fast_v3, label: "oracle (model-based, plans with the profile), GimBallFast-v3", env_id: GimBallFast-v3, controller: model-based}
  - {name: oracle_ice_v3, label: "oracle (model-based, plans with the profile), GimBallIce-v3", env_id: GimBallIce-v3, controller: model-based}
  # the v3 ladder: 3 seeds of each rung (the 4-stack dropped: it succeeded in no v2 test episode). The ice
  # rungs (but the residual, which starts as the oracle) start from the fast rung's run of the same seed
  # (a curriculum, train.py --trained-agent): from scratch, 4 of 5 ice runs stood still (docs/baselines.md).
  # In the order the pipeline trains them: the residuals, then each parent before its child, the LSTMs (the slowest) last
  - {name: fast_v3_residual_told, label: "residual PPO over the model-based controller, told μ, GimBallFast-v3", env_id: GimBallFast-v3, env_kwargs: {observe_friction: true}, algo: ppo, hyperparams: hyperparams/ppo_residual.yml, seeds: [0, 1, 2]}
  - {name: ice_v3_residual_told, label: "residual PPO over the model-based controller, told μ, GimBallIce-v3", env_id: GimBallIce-v3, env_kwargs: {observe_friction: true}, algo: ppo, hyperparams: hyperparams/ppo_residual.yml, seeds: [0, 1, 2]}
  - {name: fast_v3_floor_ahead, label: "PPO, floor ahead, GimBallFast-v3", env_id: GimBallFast-v3, env_kwargs: {observe_floor_ahead: true}, algo: ppo, hyperparams: hyperparams/ppo.yml, seeds: [0, 1, 2]}
  - {name: fast_v3_told, label: "PPO told μ, GimBallFast-v3", env_id: GimBallFast-v3, env_kwargs: {observe_friction: true}, algo: ppo, hyperparams: hyperparams/ppo.yml, seeds: [0, 1, 2]}
  - {name: ice_v3_told, label: "PPO told μ, GimBallIce-v3, from the fast task's run", parent: fast_v3_told, env_id: GimBallIce-v3, env_kwargs: {observe_friction: true}, algo: ppo, hyperparams: hyperparams/ppo.yml, seeds: [0, 1, 2]}
  - {name: fast_v3_blind, label: "PPO, blind MLP, GimBallFast-v3", env_id: GimBallFast-v3, algo: ppo, hyperparams: hyperparams/ppo.yml, seeds: [0, 1, 2]}
  - {name: ice_v3_floor_ahead, label: "PPO, floor ahead, GimBallIce-v3, from the fast task's run", parent: fast_v3_floor_ahead, env_id: GimBallIce-v3, env_kwargs: {observe_floor_ahead: true}, algo: ppo, hyperparams: hyperparams/ppo.yml, seeds: [0, 1, 2]}
  - {name: ice_v3_blind, label: "PPO, blind MLP, GimBallIce-v3, from the fast task's run", parent: fast_v3_blind, env_id: GimBallIce-v3, algo: ppo, hyperparams: hyperparams/ppo.yml, seeds: [0, 1, 2]}
  - {name: fast_v3_lstm, label: "RecurrentPPO, LSTM, GimBallFast-v3", env_id: GimBallFast-v3, algo: ppo_lstm, hyperparams: hyperparams/ppo_lstm.yml, seeds: [0, 1, 2]}
  - {name: ice_v3_lstm, label: "RecurrentPPO, LSTM, GimBallIce-v3, from the fast task's run", parent: fast_v3_lstm, env_id: GimBallIce-v3, algo: ppo_lstm, hyperparams: hyperparams/ppo_lstm.yml, seeds: [0, 1, 2]}
  # the fast task, v2 reward: 3 seeds of each rung
  - {name: fast_v2_blind, label: "PPO, blind MLP, GimBallFast-v2", env_id: GimBallFast-v2, algo: ppo, hyperparams: hyperparams/ppo.yml, seeds: [0, 1, 2]}
  - {name: fast_v2_told, label: "PPO told μ, GimBallFast-v2", env_id: GimBallFast-v2, env_kwargs: {observe_friction: true}, algo: ppo, hyperparams: hyperparams/ppo.yml, seeds: [0, 1, 2]}
  - {name: fast_v2_floor_ahead, label: "PPO, floor ahead, GimBallFast-v2", env_id: GimBallFast-v2, env_kwargs: {observe_floor_ahead: true}, algo: ppo, hyperparams: hyperparams/ppo.yml, seeds: [0, 1, 2], protocol_robots: [nominal, perturbed]}
  - {name: fast_v2_stack4, label: "PPO, 4 stacked observations, GimBallFast-v2", env_id: GimBallFast-v2, algo: ppo, hyperparams: hyperparams/ppo_stack4.yml, seeds: [0, 1, 2]}
  - {name: fast_v2_lstm, label: "RecurrentPPO, LSTM, GimBallFast-v2", env_id: GimBallFast-v2, algo: ppo_lstm, hyperparams: hyperparams/ppo_lstm.yml, seeds: [0, 1, 2]}
  - {name: fast_v2_residual_told, label: "residual PPO over the model-based controller, told μ, GimBallFast-v2", env_id: GimBallFast-v2, env_kwargs: {observe_friction: true}, algo: ppo, hyperparams: hyperparams/ppo_residual.yml, seeds: [0, 1, 2]}
  # the ice task (random low-friction zones), v2 reward: 3 seeds of each rung
  - {name: ice_v2_blind, label: "PPO, blind MLP, GimBallIce-v2", env_id: GimBallIce-v2, algo: ppo, hyperparams: hyperparams/ppo.yml, seeds: [0, 1, 2]}
  - {name: ice_v2_told, label: "PPO told μ, GimBallIce-v2", env_id: GimBallIce-v2, env_kwargs: {observe_friction: true}, algo: ppo, hyperparams: hyperparams/ppo.yml, seeds: [0, 1, 2]}
  - {name: ice_v2_floor_ahead, label: "PPO, floor ahead, GimBallIce-v2", env_id: GimBallIce-v2, env_kwargs: {observe_floor_ahead: true}, algo: ppo, hyperparams: hyperparams/ppo.yml, seeds: [0, 1, 2]}
  - {name: ice_v2_stack4, label: "PPO, 4 stacked observations, GimBallIce-v2", env_id: GimBallIce-v2, algo: ppo, hyperparams: hyperparams/ppo_stack4.yml, seeds: [0, 1, 2]}
  - {name: ice_v2_lstm, label: "RecurrentPPO, LSTM, GimBallIce-v2", env_id: GimBallIce-v2, algo: ppo_lstm, hyperparams: hyperparams/ppo_lstm.yml, seeds: [0, 1, 2]}
  - {name: ice_v2_residual_told, label: "residual PPO over the model-based controller, told μ, GimBallIce-v2", env_id: GimBallIce-v2, env_kwargs: {observe_friction: true}, algo: ppo, hyperparams: hyperparams/ppo_residual.yml, seeds: [0, 1, 2]}
  # toward the real robot (docs/environment.md, "Randomised robots"): the floor-ahead PPO above
  # (trained on the nominal robot), trained on "mild" robots, and on "hard" robots with sensor
  # noise, latency and pushes; each, and the oracle told the drawn robot or only the nominal one
  # (the datasheet), on the nominal and the perturbed test robots. On the v2 task: the v1 reward
  # pays a robot that never moves (see above).
  - {name: oracle_fast_v2_datasheet, label: "oracle planning with the nominal robot (the datasheet), GimBallFast-v2", env_id: GimBallFast-v2, controller: model-based-nominal, protocol_robots: [nominal, perturbed]}
  - {name: fast_v2_floor_ahead_mild, label: "PPO, floor ahead, trained on mild robots, GimBallFast-v2", env_id: GimBallFast-v2, env_kwargs: {observe_floor_ahead: true, robot_randomization: mild}, algo: ppo, hyperparams: hyperparams/ppo.yml, seeds: [0, 1, 2], protocol_robots: [nominal, perturbed]}
  - {name: fast_v2_floor_ahead_hard, label: "PPO, floor ahead, trained on hard robots with noise, latency and pushes, GimBallFast-v2", env_id: GimBallFast-v2, env_kwargs: {observe_floor_ahead: true, robot_randomization: hard, observation_noise: 1.0, action_latency: [0, 2], pushes: 0.2}, algo: ppo, hyperparams: hyperparams/ppo.yml, seeds: [0, 1, 2], protocol_robots: [nominal, perturbed]}
  # the v1 reward's defect: PPO on GimBallFast-v1 learnt to stand still (seed 0 of two rungs, kept)
  - {name: fast_v1_blind, label: "PPO, blind MLP (v1 reward: stands still), GimBallFast-v1", env_id: GimBallFast-v1, algo: ppo, hyperparams: hyperparams/ppo.yml, seeds: [0]}
  - {name: fast_v1_told, label: "PPO told μ (v1 reward: stands still), GimBallFast-v1", env_id: GimBallFast-v1, env_kwargs: {observe_friction: true}, algo: ppo, hyperparams: hyperparams/ppo.yml, seeds: [0]}
  # the default task's two shipped baselines, rescored under protocol v2: their records are kept
  # (benchmarks/results/protocol/), the runs behind the seeds' records are not all kept
  - {name: default_point, label: "ppo_point_mu0.2: PPO, point contact (GimBall-v0)", env_id: GimBall-v0, records: [../benchmarks/results/protocol/default_point_shipped.json, ../benchmarks/results/protocol/default_point_seeds.json]}
  - {name: default_patch, label: "ppo_patch_mu0.2: PPO, patch contact (GimBall-v0)", env_id: GimBall-v0, records: [../benchmarks/results/protocol/default_patch_shipped.json, ../benchmarks/results/protocol/default_patch_seeds.json]}
