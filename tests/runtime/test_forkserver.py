"""The process runtime's start method: a forkserver preloaded with what builds the actors."""

import multiprocessing as mp
from unittest import mock

from absl.testing import absltest

from rlff.training.build import actor_plan
from rlff.runtime import forkserver
from tests.helpers import tiny_config


class ForkserverTest(absltest.TestCase):

  def test_the_modules_of_a_recipe_through_its_partials(self):
    config = tiny_config()
    recipe = actor_plan(config, 5, 1).recipes[0]  # build_actor(make_env, make_agent, ...)
    self.assertEqual(forkserver.modules_of(recipe),
                     {"rlff.agent.actor", "rlff.envs", "rlff.training.build"})
    self.assertEqual(forkserver.modules_of(len), {"builtins"})
    self.assertEqual(forkserver.modules_of(config), set())  # Data, not a callable.

  def test_the_server_is_asked_to_preload_them(self):
    recipes = actor_plan(tiny_config(), 5, 1).recipes
    with mock.patch("multiprocessing.forkserver.set_forkserver_preload") as preload:
      context = forkserver.context(recipes, "rlff.runtime.processes")
    self.assertEqual(context.get_start_method(), "forkserver")
    preload.assert_called_once_with(["rlff.agent.actor", "rlff.envs", "rlff.runtime.processes",
                                     "rlff.training.build"])

  def test_without_a_forkserver_each_worker_is_a_fresh_interpreter(self):
    with mock.patch.object(mp, "get_all_start_methods", return_value=["spawn"]):
      self.assertEqual(forkserver.context([]).get_start_method(), "spawn")


if __name__ == "__main__":
  absltest.main()
