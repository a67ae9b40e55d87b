"""Every seed range the agents use, and the rule between them, in one place.

The rule: a seed range below another never reaches it, so that a choice made on one set has
seen none of the episodes of the sets above it.

- Training: ``train.py --seed`` s < TRAIN_SEED_LIMIT (10^8). A run's training envs reset with
  s .. s + n_envs - 1, its evaluation envs during training with s + EVAL_SEED_OFFSET onwards,
  and a resumed run goes on from s + its steps (``agents.training.plan_run`` refuses a run that
  would reach VALIDATION_SEED).
- Training's fixed evaluation set (``train.py --eval-set fixed``): from EVAL_SET_SEED (3 x 10^8),
  the same episodes at every evaluation of every run of a task, so that evaluations compare
  across a run's checkpoints and across runs; never a validation or test episode.
- Validation: from VALIDATION_SEED (5 x 10^8): choosing a training seed to ship (``agents.ship``)
  and tuning (``agents.tune``) score on these, never on the test set.
- Test: from TEST_SEED (10^9): the protocol's held-out test set (``agents.protocol``).

QUICK_CHECK_SEED (1000) is only the first seed of ``agents.evaluate``'s quick look at a policy
(``python -m agents.evaluate --policy ...``). It is not a held-out set: a training run's seeds may
reach it. Held-out numbers come from the protocol's validation and test sets.
"""

from __future__ import annotations

TRAIN_SEED_LIMIT = 10**8  # train.py --seed must stay below this
EVAL_SEED_OFFSET = 10_000  # a training run's evaluation envs: its seed + this
EVAL_SET_SEED = 3 * 10**8  # train.py --eval-set fixed: every evaluation plays EVAL_SET_SEED + i, i < episodes
VALIDATION_SEED = 5 * 10**8
TEST_SEED = 10**9
QUICK_CHECK_SEED = 1000
