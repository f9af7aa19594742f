r"""Does collecting during the update (`runtime.policy_lag=1`) learn what the synchronous default
learns? On tuning seeds 100-104 only; the comparison, stated before the first run: RESULTS, "Do
failures help?", "Collecting during the update: the check, stated before it runs".

  python launch/sweep.py --sweep=configs/sweeps/policy_lag_check.py --root=runs/policy_lag \
      --parallel=2 --actors_per_run=1

Three tasks, cheetah-run (where the update is most of an iteration) among them and one of
Gymnasium's; two arms, dense PPO and the shaping method the failures test chose
(`rlff-relative` at accumulate, alpha 1000), each at policy_lag 0 and 1, every arm at entropy
0.01 as in the failures test. The table the check reads:

  python launch/plot.py --runs=runs/policy_lag --group_by=arm --seeds=100,101,102,103,104 \
      --out=results --name=policy_lag_check \
      --compare=ppo-dense-lag1:ppo-dense-lag0,rel-end-lag1:rel-end-lag0
"""

from configs.sweeps import default

TASKS = ("cheetah-run", "walker-walk", "HalfCheetah-v5")
ARMS = {"ppo-dense": {"method": "ppo", "alpha": 1},
        "rel-end": {"method": "rlff-relative", "alpha": 1000, "sparse_mode": "accumulate"}}


def get_config():
  c = default.get_config()
  c.tasks = TASKS
  c.seeds = tuple(range(100, 105))
  c.alphas = (1,)  # Each arm sets its own.
  c.settings = ("ppo.entropy_coef=0.01",)
  for arm, fields in ARMS.items():
    for lag in (0, 1):
      c.variants[f"{arm}-lag{lag}"] = {**fields, "runtime": {"policy_lag": lag}}
  c.methods = tuple(c.variants.keys())
  return c
