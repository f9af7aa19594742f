"""launch/benchmarks/peers.py: other libraries' figures, present or saying why not."""

import importlib.util
import pathlib
import sys
from unittest import mock

from absl.testing import absltest

from configs.base import get_base_config

# bench.py's modules import each other as its script directory's `benchmarks` package.
sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "launch"))
from benchmarks import peers as bench_peers  # noqa: E402  (after the path it needs)


class BenchPeersTest(absltest.TestCase):

  def test_envpool_names_suite_tasks_in_camel_case_and_keeps_gymnasium_ids(self):
    self.assertEqual(bench_peers.envpool_id("walker-walk"), "WalkerWalk-v1")
    self.assertEqual(bench_peers.envpool_id("cartpole-balance"), "CartpoleBalance-v1")
    self.assertEqual(bench_peers.envpool_id("Walker2d-v5"), "Walker2d-v5")

  def test_a_library_that_is_not_installed_is_a_reason_not_an_error(self):
    installed = importlib.util.find_spec

    def without(*names):
      return lambda name, *args: None if name in names else installed(name, *args)

    with mock.patch.object(bench_peers.importlib.util, "find_spec", without("envpool")):
      self.assertEqual(bench_peers.envpool_steps_per_second("walker-walk", 0.1, 4),
                       "envpool is not installed")
    with mock.patch.object(bench_peers.importlib.util, "find_spec", without("stable_baselines3")):
      self.assertEqual(bench_peers.sb3_train_steps_per_second("Hopper-v5", 4096,
                                                              get_base_config().ppo),
                       "stable_baselines3 is not installed")
    with mock.patch.object(bench_peers.importlib.util, "find_spec", without("shimmy")):
      reason = bench_peers.sb3_train_steps_per_second("walker-walk", 4096, get_base_config().ppo)
      if importlib.util.find_spec("stable_baselines3") is not None:
        self.assertEqual(reason, "shimmy is not installed")  # Only dm_control tasks need it.

  def test_envpool_figure_where_it_is_installed(self):
    if importlib.util.find_spec("envpool") is None:
      self.skipTest("envpool is not installed (not a dependency)")
    self.assertGreater(bench_peers.envpool_steps_per_second("cartpole-balance", 0.2, 4), 0)
    self.assertEqual(bench_peers.envpool_steps_per_second("walker-sideways", 0.2, 4),
                     "EnvPool has no WalkerSideways-v1")


if __name__ == "__main__":
  absltest.main()
