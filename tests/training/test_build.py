"""Building a run: the actors' plan and seeds, the agent, the learner and its method."""

import json
import os
import pathlib
from unittest import mock

from absl.testing import absltest
import torch

from rlff.agent import compiled_step
from rlff.errors import UserError
from rlff.training import build, layout
from rlff.training.config import resolve
from rlff.training.train import train
from tests.helpers import read_metrics, tiny_config


class BuildTest(absltest.TestCase):

  def test_plan_splits_environments_and_keeps_their_seeds(self):
    config = tiny_config(**{"ppo.num_envs": 5, "runtime.num_actors": 2, "seed": 2})
    plan = build.actor_plan(config, 5, 1)
    self.assertEqual(plan.envs_per_actor, (3, 2))
    self.assertEqual([r.args[2] for r in plan.recipes], [[20000, 20001, 20002], [20003, 20004]])
    self.assertEqual(build.env_seeds(config), [20000, 20001, 20002, 20003, 20004])

  def test_env_specs(self):
    self.assertEqual(build.env_specs("cartpole-balance"), (5, 1))
    self.assertEqual(build.env_specs("walker-walk"), (24, 6))

  def test_a_dense_twin_is_judged_on_its_sparse_task(self):
    """Trained on cartpole-swingup, judged on cartpole-swingup_sparse: an untrained policy
    never has the pole up and centred, so its sparse return is 0 where its dense one is not."""
    judged = {}
    for eval_task in ("", "cartpole-swingup_sparse"):
      config = tiny_config(task="cartpole-swingup", **{"eval.task": eval_task,
                                                      "eval.every_steps": 0})
      self.assertEqual(build.eval_task(config), eval_task or "cartpole-swingup")
      run_dir = self.create_tempdir().full_path
      train(config, run_dir, tensorboard=False)
      judged[eval_task] = float(read_metrics(run_dir)[-1]["eval/episode_return"])
    self.assertGreater(judged[""], 1.0)
    self.assertEqual(judged["cartpole-swingup_sparse"], 0.0)

  def test_an_eval_task_must_take_the_same_observations_and_actions(self):
    config = tiny_config(task="cartpole-swingup", **{"eval.task": "walker-walk"})
    with self.assertRaisesRegex(UserError, r"^eval.task=walker-walk has observation and action "
                                r"sizes \(24, 6\), cartpole-swingup has \(5, 1\)"):
      build.check_eval_task(config, build.env_specs("cartpole-swingup"))
    with self.assertRaisesRegex(UserError, "unknown"):
      resolve(tiny_config(**{"eval.task": "cartpole-nosuchtask"}))

  def test_an_update_that_cannot_compile_falls_back_when_chosen_and_stops_when_asked(self):
    """An inductor error at the first step: where the layout chose the compiled update the
    run warns once and is the eager run to the digit, recording eager; where the config asked
    for it the run stops in one line, having written nothing."""
    def failing(*compiled):
      def step(*args):
        raise RuntimeError("inductor: C++ compile error\n(the compiler's output)")
      return step

    eager_dir, fallen_dir = (self.create_tempdir().full_path for _ in range(2))
    train(tiny_config(), eager_dir, tensorboard=False)
    with mock.patch.object(compiled_step, "_compile", failing), \
         mock.patch.object(layout, "has_compiler", lambda: True):
      with self.assertLogs(level="WARNING") as logs:
        train(tiny_config(**{"runtime.compiled_update": None}), fallen_dir, tensorboard=False)
      asked = pathlib.Path(self.create_tempdir().full_path) / "asked"
      with self.assertRaisesRegex(UserError, r"^runtime.compiled_update=true: the update cannot "
                                  r"be compiled here \(RuntimeError: inductor: C\+\+ compile "
                                  r"error\); unset it"):
        train(tiny_config(**{"runtime.compiled_update": True}), asked, tensorboard=False)
    falls = [line for line in logs.output if "cannot be compiled here" in line]
    self.assertLen(falls, 1)
    self.assertEqual(read_metrics(fallen_dir), read_metrics(eager_dir))
    recorded = json.loads((pathlib.Path(fallen_dir) / "config.json").read_text())
    self.assertFalse(recorded["runtime"]["compiled_update"])
    self.assertFalse(asked.exists())

  def test_when_the_update_falls_back_so_do_the_methods_own_steps(self):
    """D's step is compiled where PPO's is: where PPO's cannot be, D's steps are eager too,
    rather than failing at D's first update."""
    def failing(*compiled):
      def step(*args):
        raise RuntimeError("inductor: C++ compile error")
      return step

    config = tiny_config(**{"method": "self-imitation", "runtime.compiled_update": True})
    with mock.patch.object(compiled_step, "_compile", failing), \
         mock.patch.object(layout, "has_compiler", lambda: True), self.assertLogs(level="WARNING"):
      learner, (obs_dim, act_dim), _ = build.learner_for(config, compile_may_fall_back=True)
      d = learner.relabeller.discriminator
      metrics = d.update(*(torch.zeros(600, n) for n in (obs_dim, act_dim, obs_dim, act_dim)))
    self.assertIn("disc/loss", metrics)
    self.assertFalse(config.runtime.compiled_update)

  def test_a_cache_directory_that_cannot_be_made(self):
    """torch makes its compiler's cache directory when torch._dynamo is first imported (the
    eager update's Adam does it too): a chosen compiled update falls back and torch gets a
    private directory; an asked-for one stops in one line."""
    blocker = pathlib.Path(self.create_tempdir().full_path) / "a-file"
    blocker.write_text("")
    with mock.patch.dict(os.environ, {"TORCHINDUCTOR_CACHE_DIR": str(blocker / "cache")}):
      self.assertRegex(compiled_step.cache_dir_problem(),
                       r"cache directory .*a-file/cache cannot be made \(Not a directory\)")
      with self.assertRaisesRegex(UserError, r"^runtime.compiled_update=true: the compiler's "
                                  r"cache directory .* cannot be made"):
        build._check_compiler_cache(tiny_config(**{"runtime.compiled_update": True}), False)
      config = tiny_config(**{"runtime.compiled_update": True})
      build._check_compiler_cache(config, True)
      self.assertFalse(config.runtime.compiled_update)
      self.assertIsNone(compiled_step.cache_dir_problem())  # The private one can be made.
      self.assertIn("rlff-torch-cache-", os.environ["TORCHINDUCTOR_CACHE_DIR"])

  def test_learner_is_handed_its_method(self):
    config = resolve(tiny_config(task="walker-walk", method="rlff"))
    learner = build.make_learner(config, build.make_agent(config, 24, 6), 24, 6, 10)
    relabeller = learner.relabeller
    self.assertEqual(relabeller.method.name, "rlff")
    self.assertIsNotNone(relabeller.discriminator)
    self.assertEqual(relabeller.reference[0].shape[1], 24)
    self.assertEqual(relabeller.parameters, {"lambda1": 0.1, "use_discriminator": True,
                                             "use_advantage": True, "advantage": "aux_critic",
                                             "normalize_advantage": False,
                                             "advantage_form": "sigmoid", "beta": 1.0,
                                             "failure_term": "additive"})
    self.assertIsNotNone(relabeller.aux_critic)
    ppo = build.make_learner(resolve(tiny_config()), build.make_agent(config, 5, 1), 5, 1, 10)
    self.assertIsNone(ppo.relabeller.discriminator)
    self.assertIsNone(build.reference_tensors(tiny_config()))


if __name__ == "__main__":
  absltest.main()
