"""runtime.layout: what the rule picks per machine, what a setting keeps, what a resume keeps."""

import json
import pathlib
from unittest import mock

from absl.testing import absltest, parameterized

from configs.base import get_base_config
from rlff.errors import UserError
from rlff.training import layout
from rlff.training.config import resolve
from rlff.training.train import train
from tests.helpers import read_metrics, tiny_config


def chosen(cores, **settings):
  config = get_base_config()
  config.task = "cheetah-run"
  for key, value in settings.items():
    group, name = key.split(".")
    config[group][name] = value
  with mock.patch.object(layout, "cores", return_value=cores):
    r = resolve(config).runtime
  return r.kind, r.num_actors, r.learner_threads


def _compiled(**settings) -> bool:
  config = get_base_config()
  for key, value in settings.items():
    group, name = key.split(".")
    config[group][name] = value
  with mock.patch.object(layout, "cores", return_value=2):
    return resolve(config).runtime.compiled_update


class ChooseTest(parameterized.TestCase):

  @parameterized.named_parameters(
      ("two_cores", 2, {}, ("processes", 2, 1)),
      ("one_core", 1, {}, ("inprocess", 1, 1)),
      ("eight_cores", 8, {}, ("processes", 8, 1)),
      ("more_cores_than_envs", 64, {}, ("processes", 32, 1)),
      ("policy_lag", 2, {"runtime.policy_lag": 1}, ("processes", 1, 1)),
      ("policy_lag_four_cores", 4, {"runtime.policy_lag": 1}, ("processes", 3, 1)),
      ("policy_lag_one_core", 1, {"runtime.policy_lag": 1}, ("inprocess", 1, 1)),
      ("set_actors_kept", 2, {"runtime.num_actors": 1}, ("processes", 1, 1)),
      ("set_threads_kept", 2, {"runtime.learner_threads": 2}, ("processes", 2, 2)),
      ("set_kind_kept", 2, {"runtime.kind": "inprocess"}, ("inprocess", 1, 1)),
      ("ray_counts_this_machine", 4, {"runtime.kind": "ray"}, ("ray", 4, 1)),
      ("fixed", 8, {"runtime.layout": "fixed"}, ("processes", 2, 1)),
      ("fixed_one_core", 1, {"runtime.layout": "fixed"}, ("processes", 1, 1)),
  )
  def test_rule(self, cores, settings, expected):
    self.assertEqual(chosen(cores, **settings), expected)

  def test_a_recorded_layout_wins_over_the_machine(self):
    config = get_base_config()
    recorded = {"runtime": {"kind": "processes", "num_actors": 2, "learner_threads": 2,
                            "compiled_update": False}}  # Set.
    with mock.patch.object(layout, "cores", return_value=1):
      r = resolve(config, recorded).runtime
    self.assertEqual((r.kind, r.num_actors, r.learner_threads), ("processes", 2, 2))

  def test_the_choice_is_logged(self):
    lines = []
    for found in (True, False):
      with mock.patch.object(layout, "cores", return_value=2), mock.patch.object(
          layout, "has_compiler", return_value=found):
        resolve(get_base_config(), log_layout=lines.append)
    self.assertEqual(lines, [
        "runtime.layout=auto on 2 core(s): 2 actor(s) as processes, 16 environments each, the "
        "learner on 1 thread(s), compiled update (one actor per core; the learner on one thread; "
        "a C++ compiler is here, so its update is compiled)",
        "runtime.layout=auto on 2 core(s): 2 actor(s) as processes, 16 environments each, the "
        "learner on 1 thread(s), eager update (one actor per core; the learner on one thread; "
        "no C++ compiler, so its update runs eagerly)"])

  def test_the_update_is_compiled_where_a_compiler_is_found(self):
    for found in (True, False):
      with mock.patch.object(layout, "has_compiler", return_value=found):
        self.assertEqual(_compiled(), found)
        self.assertFalse(_compiled(**{"runtime.layout": "fixed"}))
        self.assertFalse(_compiled(**{"runtime.compiled_update": False}))
    with mock.patch.object(layout, "has_compiler", return_value=True):
      self.assertTrue(_compiled(**{"runtime.compiled_update": True}))

  def test_a_compiled_update_without_a_compiler_is_one_line(self):
    with mock.patch.object(layout, "has_compiler", return_value=False):
      with self.assertRaisesRegex(UserError, r"^runtime.compiled_update=true needs a C\+\+ "
                                             r"compiler \(g\+\+, c\+\+ or clang\+\+\) on PATH"):
        _compiled(**{"runtime.compiled_update": True})

  def test_an_unknown_layout_is_one_line(self):
    config = get_base_config()
    config.runtime.layout = "fastest"
    with self.assertRaisesRegex(UserError, r"^runtime.layout must be one of auto, fixed, got "
                                           r"'fastest'$"):
      resolve(config)


class ResumeTest(absltest.TestCase):

  def test_a_resume_on_another_machine_keeps_the_recorded_layout(self):
    # Unset, as a user's config leaves them; the layout chosen on "2 cores" is recorded.
    config = tiny_config(**{"runtime.kind": None, "runtime.num_actors": None,
                            "runtime.learner_threads": None})
    straight, interrupted = (self.create_tempdir().full_path for _ in range(2))
    with mock.patch.object(layout, "cores", return_value=2):
      train(config, straight, tensorboard=False)
      train(config, interrupted, tensorboard=False, callback=lambda row: row["iteration"] == 2)
    recorded = json.loads((pathlib.Path(interrupted) / "config.json").read_text())["runtime"]
    self.assertEqual((recorded["kind"], recorded["num_actors"], recorded["learner_threads"]),
                     ("processes", 2, 1))
    with mock.patch.object(layout, "cores", return_value=1):  # Would choose inprocess, 1 actor.
      train(config, interrupted, resume=True, tensorboard=False)
    self.assertEqual(
        json.loads((pathlib.Path(interrupted) / "config.json").read_text())["runtime"], recorded)
    self.assertEqual(read_metrics(straight), read_metrics(interrupted))

  def test_a_run_recorded_before_layouts_resumes(self):
    run_dir = self.create_tempdir().full_path
    config = tiny_config()
    train(config, run_dir, tensorboard=False, callback=lambda row: True)
    path = pathlib.Path(run_dir) / "config.json"
    stored = json.loads(path.read_text())
    del stored["runtime"]["layout"]
    path.write_text(json.dumps(stored))
    result = train(config, run_dir, resume=True, tensorboard=False)
    self.assertEqual(result["step"], 768)

  def test_a_run_recorded_before_the_compiled_update_resumes_eager(self):
    run_dir = self.create_tempdir().full_path
    config = tiny_config(**{"runtime.compiled_update": None})
    with mock.patch.object(layout, "has_compiler", return_value=False):
      train(config, run_dir, tensorboard=False, callback=lambda row: True)
    path = pathlib.Path(run_dir) / "config.json"
    stored = json.loads(path.read_text())
    del stored["runtime"]["compiled_update"]
    path.write_text(json.dumps(stored))
    with mock.patch.object(layout, "has_compiler", return_value=True):  # auto would compile.
      train(config, run_dir, resume=True, tensorboard=False)
    self.assertFalse(json.loads(path.read_text())["runtime"]["compiled_update"])

  @absltest.skipUnless(layout.has_compiler(), "torch.compile needs a C++ compiler")
  def test_a_compiled_run_resumes_exactly(self):
    config = tiny_config(**{"runtime.compiled_update": True})
    straight, interrupted = (self.create_tempdir().full_path for _ in range(2))
    train(config, straight, tensorboard=False)
    train(config, interrupted, tensorboard=False, callback=lambda row: row["iteration"] == 2)
    train(config, interrupted, resume=True, tensorboard=False)
    self.assertEqual(read_metrics(straight), read_metrics(interrupted))

  def test_another_thread_count_on_resume_is_refused(self):
    run_dir = self.create_tempdir().full_path
    train(tiny_config(), run_dir, tensorboard=False, callback=lambda row: True)
    with self.assertRaisesRegex(UserError, r"runtime.learner_threads: 1 -> 2"):
      train(tiny_config(**{"runtime.learner_threads": 2}), run_dir, resume=True,
            tensorboard=False)


if __name__ == "__main__":
  absltest.main()
