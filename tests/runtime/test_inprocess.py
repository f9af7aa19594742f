"""The in-process runtime, and every runtime agreeing with it sample for sample."""

import numpy as np
import torch
from absl.testing import absltest

from rlff.training.build import actor_plan, env_specs, make_agent
from rlff.agent.episodes import policy_mean, run_episodes
from rlff.envs import make_environment
from rlff.training.evaluation import eval_seeds
from rlff.runtime import make_runtime
from tests.helpers import tiny_config


def collect_twice(kind: str, num_actors: int):
  config = tiny_config(**{"runtime.num_actors": num_actors, "ppo.num_envs": 5})
  obs_dim, act_dim = env_specs(config.task)
  torch.manual_seed(0)
  first, second = make_agent(config, obs_dim, act_dim), make_agent(config, obs_dim, act_dim)
  with torch.no_grad():
    second.log_std.fill_(-1.0)
  second.normalizer.update(torch.randn(100, obs_dim) * 2)
  out = []
  with make_runtime(kind, actor_plan(config, obs_dim, act_dim)) as runtime:
    runtime.start(first.policy_variables())
    for agent in (first, second):
      rollout = runtime.collect(agent.policy_variables())
      out.append((agent, {k: v.copy() for k, v in vars(rollout).items() if k != "episodes"}))
  return config, out


class RuntimeTest(absltest.TestCase):

  def test_shapes_and_parameter_sync(self):
    for kind in ("inprocess", "processes"):
      config, results = collect_twice(kind, num_actors=2)
      t, b = config.ppo.unroll_length, config.ppo.num_envs
      for agent, arrays in results:
        self.assertEqual(arrays["observation"].shape, (t, b, 5))
        self.assertEqual(arrays["next_observation"].shape, (t, b, 5))
        self.assertEqual(arrays["action"].shape, (t, b, 1))
        for key in ("log_prob", "reward", "dense_reward", "discount", "last"):
          self.assertEqual(arrays[key].shape, (t, b), key)
        # The stored log-probabilities are those of the published parameters.
        with torch.no_grad():
          log_prob = agent.distribution(torch.from_numpy(arrays["observation"])).log_prob(
              torch.from_numpy(arrays["action"])).sum(-1).numpy()
        np.testing.assert_allclose(arrays["log_prob"], log_prob, rtol=1e-4, atol=1e-4,
                                   err_msg=kind)
      # Consecutive rollouts continue the same episodes.
      np.testing.assert_array_equal(results[1][1]["observation"][0],
                                    results[0][1]["next_observation"][-1])

  def test_runtimes_and_layouts_agree_sample_for_sample(self):
    _, reference = collect_twice("inprocess", num_actors=1)
    for kind, actors in (("inprocess", 3), ("processes", 2)):
      _, other = collect_twice(kind, num_actors=actors)
      for (_, a), (_, b) in zip(reference, other):
        for key in a:
          np.testing.assert_allclose(a[key], b[key], rtol=1e-6, atol=1e-6,
                                     err_msg=f"{kind}/{actors}: {key}")

  def test_evaluation_on_the_actors(self):
    config = tiny_config(**{"runtime.num_actors": 2, "ppo.num_envs": 4})
    obs_dim, act_dim = env_specs(config.task)
    torch.manual_seed(0)
    agent = make_agent(config, obs_dim, act_dim)
    variables = agent.policy_variables()
    seeds = eval_seeds(0, 3)
    # In this process, all three in one batch, on fresh environments.
    want = run_episodes([make_environment(config.task, s, alpha=1) for s in seeds],
                        policy_mean(agent))
    with make_runtime("inprocess", actor_plan(config, obs_dim, act_dim)) as runtime:
      runtime.collect(variables)
      undisturbed = runtime.collect(variables).observation.copy()
    for kind in ("inprocess", "processes"):
      with make_runtime(kind, actor_plan(config, obs_dim, act_dim)) as runtime:
        runtime.start(variables)
        runtime.collect(variables)
        got = runtime.evaluate(variables, seeds)
        self.assertEqual(runtime.evaluate(variables, seeds), got)  # Same start states again.
        np.testing.assert_allclose([e["return"] for e in got], want, rtol=1e-4, err_msg=kind)
        # Training continues as if nothing happened: evaluation has environments of its own.
        np.testing.assert_array_equal(runtime.collect(variables).observation, undisturbed)


if __name__ == "__main__":
  absltest.main()
