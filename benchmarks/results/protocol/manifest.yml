title: "Baselines on the held-out test protocol"
intro: >-
  Each record is the output of `MUJOCO_GL=egl python -m agents.evaluate --protocol test --policy RUN [RUN ...]
  --episodes 5 --json FILE` (its command, runs and wall times are in the record; docs/protocol.md defines the test
  set, the buckets, the success rule and the interval). They are rendered from the records alone into the one results page,
  benchmarks/results/baselines/RESULTS.md, by `python -m agents.baselines report` (agents/baselines.yml folds this list in).
  Every cell: IQM over the training runs [95 % two-level bootstrap interval over runs and their 5 episodes].
  The training runs ran one at a time on this project's 2-core machine, each alongside one protocol evaluation or
  the test suite for part of its time: their wall times are an upper bound on an idle machine's. Those trained on
  2026-12-17 (ppo_robust seeds 13 and 15 retrained, the warm-started ice runs) ran up to four at a time: their
  wall times are about three times an idle machine's. The warm-started runs are evaluated at their final model
  (after 0.5 M steps on the ice task): their best models by the training-time evaluation (5 episodes) lie at
  25 k and 50 k steps, next to the parent.
  Success is scored under protocol v2 (docs/protocol.md: no early end, mean cross-track <= 5 cm, >= 90 % of the
  feasible profile's reference distance, <= 5 % of the time slipping), v1's rule beside it. Records with the
  progress over the schedule were rescored by `python -m agents.protocol_results --rescore FILE...`; the shipped
  policies whose records lacked it (ppo_point_mu0.2, ppo_patch_mu0.2, ppo_robust_blind on the fast task,
  ppo_lstm_ice) were re-measured on 2026-12-18 with the same command; runs whose folders are gone cannot be, and
  show "–" under v2. The oracle's records were made by `python -m agents.evaluate --protocol test --policy
  model-based --env-id ENV_ID --episodes 5 --json FILE`; the model-based controller before the profile (its own
  speed limits at half the friction budget) no longer exists in the code, and its v1 records are kept to show what
  the profile changed.
baselines:
  - {label: "ppo_point_mu0.2: PPO, point contact (default task)", record: [default_point_shipped.json, default_point_seeds.json]}
  - {label: "ppo_patch_mu0.2: PPO, patch contact (default task)", record: [default_patch_shipped.json, default_patch_seeds.json]}
  - {label: "oracle: the model-based controller planning with the feasible profile (GimBall-v0)", record: oracle_gimballv0.json}
  - {label: "model-based controller before the profile, with its own speed limits (default task)", record: default_model_based.json}
  - {label: "ppo_robust: PPO, μ observed (fast task)", record: fast_told.json}
  - {label: "ppo_robust_blind: PPO, blind (fast task)", record: fast_blind.json}
  - {label: "ppo_robust_blind, shipped seed re-measured (fast task)", record: fast_blind_shipped.json}
  - {label: "oracle: the model-based controller planning with the feasible profile (GimBallFast-v1)", record: oracle_gimballfastv1.json}
  - {label: "model-based controller before the profile, with its own speed limits (fast task)", record: fast_model_based.json}
  - {label: "blind MLP (GimBallIce-v0)", record: ice_blind.json}
  - {label: "4 stacked observations (GimBallIce-v0)", record: [ice_stack4.json, ice_stack4_s1.json, ice_stack4_s2.json]}
  - {label: "ppo_lstm_ice: RecurrentPPO, LSTM (GimBallIce-v0)", record: [ice_lstm.json, ice_lstm_shipped.json, ice_lstm_s2.json]}
  - {label: "PPO, μ observed, trained on GimBallIce-v0", record: [ice_told_s0.json, ice_told_s1.json, ice_told_s2.json]}
  - {label: "ppo_robust, μ observed, on the ice test set", record: ice_told_shipped.json}
  - {label: "ppo_robust_blind, blind, on the ice test set", record: ice_robust_blind_shipped.json}
  - {label: "blind MLP, 0.5 M steps on GimBallIce-v0 warm-started from ppo_robust_blind", record: ice_cur_blind.json}
  - {label: "4 stacked observations, 0.5 M steps on GimBallIce-v0 warm-started from ppo_robust_blind", record: ice_cur_stack4.json}
  - {label: "oracle: the model-based controller planning with the feasible profile (GimBallIce-v1)", record: oracle_gimballicev1.json}
  - {label: "model-based controller before the profile, with its own speed limits (knows the zones)", record: ice_model_based.json}
