"""The sweep grid: runs, their directories and commands, sparse modes, bad grids; a finished
run's record, archived and restored."""

import errno
import json
import pathlib
import subprocess
import tarfile
from unittest import mock

from absl.testing import absltest

from rlff.sweeps import sweep
from rlff.errors import UserError
from tests.helpers import ROOT

SCRIPTS = sweep.Scripts.in_checkout(ROOT)


class GridTest(absltest.TestCase):

  def test_runs_and_directories(self):
    runs = sweep.grid("/r", SCRIPTS, tasks=["walker-walk"], methods=["ppo-dense", "rlff"],
                      seeds=[0, 1], alphas=[5, 10], steps=1000, settings=[("ppo.epochs", "3")])
    self.assertEqual([r.name for r in runs], [
        "walker-walk/ppo-dense-alpha1/seed0", "walker-walk/ppo-dense-alpha1/seed1",
        "walker-walk/rlff-alpha5/seed0", "walker-walk/rlff-alpha5/seed1",
        "walker-walk/rlff-alpha10/seed0", "walker-walk/rlff-alpha10/seed1"])
    self.assertEqual(runs[0].run_dir, pathlib.Path("/r/walker-walk/ppo-dense-alpha1/seed0"))
    command = runs[-1].command(resume=False)
    self.assertIn(f"--config={ROOT}/configs/walker.py:task=walker-walk,method=rlff,alpha=10,"
                  "seed=1,steps=1000", command)
    self.assertIn("--config.ppo.epochs=3", command)
    self.assertNotIn("--resume", command)
    self.assertIn("--resume", runs[0].command(resume=True))
    # A task without a domain config file uses the base config.
    other = sweep.grid("/r", SCRIPTS, ["cartpole-balance"], ["ppo"], [0], [1])[0].command(
        resume=False)
    self.assertTrue(any(a.startswith(f"--config={ROOT}/configs/base.py:") for a in other))

  def test_bad_grid(self):
    with self.assertRaisesRegex(UserError, "unknown method or variant 'sac'"):
      sweep.grid("/r", SCRIPTS, ["walker-walk"], ["sac"], [0], [1])
    with self.assertRaisesRegex(UserError, "unknown task"):
      sweep.grid("/r", SCRIPTS, ["walker-fly"], ["ppo"], [0], [1])
    with self.assertRaisesRegex(UserError, "at least one"):
      sweep.grid("/r", SCRIPTS, ["walker-walk"], ["ppo"], [], [1])
    with self.assertRaisesRegex(UserError, "unknown sparse mode 'sum'"):
      sweep.grid("/r", SCRIPTS, ["walker-walk"], ["ppo"], [0], [1], sparse_modes=["sum"])

  def test_sparse_modes_are_an_axis_with_their_own_directories(self):
    runs = sweep.grid("/r", SCRIPTS, ["walker-walk"], ["ppo", "rlff"], [0], [10],
                      sparse_modes=["accumulate", "sample"])
    self.assertEqual([r.name for r in runs], [
        "walker-walk/ppo-alpha10/seed0", "walker-walk/ppo-alpha10-sample/seed0",
        "walker-walk/rlff-alpha10/seed0", "walker-walk/rlff-alpha10-sample/seed0"])
    self.assertNotIn("sparse_mode", runs[0].command(resume=False)[2])
    self.assertTrue(runs[1].command(resume=False)[2].endswith(",sparse_mode=sample"))

  def test_variants_may_nest_their_settings(self):
    variants = {"rlff-shared": {"method": "rlff", "shaping": {"advantage": "shared_critic"}}}
    run = sweep.grid("/r", SCRIPTS, ["walker-walk"], ["rlff-shared"], [0], [10],
                     variants=variants)[0]
    self.assertEqual(run.name, "walker-walk/rlff-shared-alpha10/seed0")
    command = run.command(resume=False)
    self.assertIn("--config.shaping.advantage=shared_critic", command)
    self.assertIn("method=rlff", command[2])

  def test_a_variant_may_set_values_per_task(self):
    variants = {"bonus": {"method": "ppo-bonus", "shaping": {"beta": 2.0},
                          "per_task": {"walker-walk": {"shaping": {"bonus": 0.25}},
                                       "Hopper-v5": {"shaping": {"bonus": -0.5}}}}}
    runs = sweep.grid("/r", SCRIPTS, ["walker-walk", "Hopper-v5"], ["bonus"], [0], [10],
                      variants=variants)
    walker, hopper = (run.command(resume=False) for run in runs)
    self.assertIn("--config.shaping.bonus=0.25", walker)
    self.assertIn("--config.shaping.bonus=-0.5", hopper)
    self.assertIn("--config.shaping.beta=2.0", hopper)
    self.assertFalse(any("per_task" in a for a in walker))
    with self.assertRaisesRegex(UserError, "'bonus' has no per_task settings for cheetah-run"):
      sweep.grid("/r", SCRIPTS, ["cheetah-run"], ["bonus"], [0], [10], variants=variants)

  def test_gymnasium_tasks_use_their_config_files(self):
    run = sweep.grid("/r", SCRIPTS, ["Walker2d-v5"], ["ppo"], [0], [10])[0]
    self.assertEqual(run.name, "Walker2d-v5/ppo-alpha10/seed0")
    self.assertTrue(run.command(False)[2].startswith(f"--config={ROOT}/configs/gym/walker2d.py:"))

  def test_every_shipped_sweep_config_is_a_valid_grid(self):
    import importlib
    names = sorted(p.stem for p in (ROOT / "configs" / "sweeps").glob("*.py")
                   if p.stem != "__init__")
    self.assertContainsSubset({"default", "fig1", "fig2", "sound_rlff", "gym_alive"}, names)
    for name in names:
      c = importlib.import_module(f"configs.sweeps.{name}").get_config()
      runs = sweep.grid("/r", SCRIPTS, list(c.tasks), list(c.methods), list(c.seeds),
                        list(c.alphas), c.steps, [sweep.parse_setting(s) for s in c.settings],
                        {k: v.to_dict() for k, v in c.variants.items()}, list(c.sparse_modes))
      self.assertNotEmpty(runs, name)
    alive = importlib.import_module("configs.sweeps.gym_alive").get_config()
    run = sweep.grid("/r", SCRIPTS, ["Hopper-v5"], ["rlff-noterm"], [30], [10],
                     variants={k: v.to_dict() for k, v in alive.variants.items()})[0]
    self.assertIn("--config.gym.terminate_when_unhealthy=false", run.command(resume=False))

  def test_the_failures_test_takes_only_the_failure_term_from_its_ablation(self):
    from configs.sweeps import failures_heldout
    from rlff.methods import registry
    c = failures_heldout.get_config()
    self.assertEqual((len(c.tasks), c.seeds, c.alphas), (8, tuple(range(50, 60)), (10,)))
    plus = registry.flatten(registry.VARIANTS["rlff-plus"])
    no_d = registry.flatten(c.variants["rlff-plus-no-d"].to_dict())
    self.assertEqual(no_d, {**plus, "shaping.use_discriminator": False})

  def test_the_relative_test_is_its_tuning_candidate_on_other_seeds(self):
    from configs.sweeps import relative_heldout, relative_tuning, sparsity_pilot
    from rlff.methods import registry
    for setting, suffix in relative_tuning.SUFFIX.items():
      tuned = relative_tuning.get_config(setting)
      test = relative_heldout.get_config(f"{setting},q25-l3")
      arm = f"rel-q25-l3-{suffix}"
      self.assertEqual(test.variants[arm].to_dict(), tuned.variants[arm].to_dict())
      shuffled = registry.flatten(test.variants[f"{arm}-shuffled"].to_dict())
      self.assertEqual(shuffled, {**registry.flatten(tuned.variants[arm].to_dict()),
                                  "failures.labels": "shuffled"})
      self.assertEqual(test.seeds, tuple(range(60, 70)))
      self.assertFalse(set(test.seeds) & set(tuned.seeds))
      # Sparse PPO is the pilot's arm of the same name.
      sparse = relative_heldout.SPARSE[setting]
      self.assertEqual(test.variants[sparse].to_dict(),
                       sparsity_pilot.get_config().variants[sparse].to_dict()
                       | {"sparse_mode": test.variants[sparse].sparse_mode})
      # With no candidate named, the one the tuning chose.
      self.assertEqual(relative_heldout.get_config(setting).methods[0],
                       f"rel-{relative_tuning.CHOSEN}-{suffix}")
    with self.assertRaisesRegex(ValueError, "CANDIDATE one of"):
      relative_heldout.get_config("end,q99")

  def test_the_episodic_test_is_its_plan_on_seeds_nothing_was_chosen_on(self):
    from configs.sweeps import episodic_heldout, episodic_tuning, sparsity_pilot
    chosen = {"sil": "sil-paper", "self-imitation": "si-paper", "ircr": "ircr-narrow",
              "rrd": "rrd-paper", "contrast": "contrast-q25-l1"}
    with mock.patch.dict(episodic_tuning.CHOSEN, chosen, clear=True):
      c = episodic_heldout.get_config()
      runs = sweep.grid("/r", SCRIPTS, c.tasks, c.methods, c.seeds, c.alphas,
                        settings=[s.split("=") for s in c.settings],
                        variants={k: v.to_dict() for k, v in c.variants.items()})
      gaps, compares = episodic_heldout.gaps(), episodic_heldout.compares()
    self.assertEqual(len(runs), 5 * 8 * 10)
    self.assertFalse(set(c.seeds) & set(episodic_tuning.get_config().seeds))
    self.assertEqual(c.settings, episodic_tuning.get_config().settings)
    pilot = sparsity_pilot.get_config()
    self.assertEqual(c.variants["ppo-end"].to_dict(), pilot.variants["ppo-end"].to_dict())
    self.assertEqual(c.methods[:3], ("ppo-dense", "ppo-end", "rlff-relative-end"))
    for name in chosen.values():
      self.assertEqual(c.variants[f"{name}-end"].to_dict(),
                       {"method": name, **episodic_tuning.END})
    self.assertIn("contrast-q25-l1-end:ircr-narrow-end", compares.split(","))
    self.assertIn("sil-paper-end:ppo-end", compares.split(","))
    self.assertEqual(len(gaps.split(",")), 6)
    # Until every tuning has chosen, there is no test to run.
    with mock.patch.dict(episodic_tuning.CHOSEN, {"ircr": "ircr-narrow"}, clear=True):
      with self.assertRaisesRegex(ValueError, "not chosen for sil, self-imitation, rrd, "
                                              "contrast"):
        episodic_heldout.get_config()

  def test_the_package_is_told_where_the_scripts_are(self):
    scripts = sweep.Scripts.in_checkout("/elsewhere")
    command = sweep.grid("/r", scripts, ["walker-walk"], ["ppo"], [0], [1])[0].command(False)
    self.assertEqual(command[1], "/elsewhere/launch/run.py")

  def test_error_line(self):
    self.assertEqual(sweep.error_line("I0 starting\nrun.py: error: /x.npz: no such file\n"),
                     "/x.npz: no such file")
    self.assertEqual(sweep.error_line("a\nTraceback\nValueError: boom\n"), "ValueError: boom")


def write_run(run, last_step: int, checkpoint_at: int | None = None):
  """A run directory as training leaves it: config.json, metrics.csv to `last_step`, and a
  checkpoint at `checkpoint_at` if given."""
  run.run_dir.mkdir(parents=True)
  (run.run_dir / "config.json").write_text(json.dumps({"steps": 1000, "task": run.task}))
  rows = "".join(f"{step},{step / 100}\n" for step in range(250, last_step + 1, 250))
  (run.run_dir / "metrics.csv").write_text("step,eval/episode_return\n" + rows)
  if checkpoint_at is not None:
    checkpoints = run.run_dir / "checkpoints"
    checkpoints.mkdir()
    (checkpoints / f"ckpt-{checkpoint_at:010d}.pt").write_bytes(b"x")
    (checkpoints / "latest").write_text(f"ckpt-{checkpoint_at:010d}.pt")


class ArchiveTest(absltest.TestCase):

  def test_the_records_place_is_not_ignored_by_git(self):
    """docs/sweeps.md keeps archives in results/runs/ so that they are committed; an ignore
    rule matching it once dropped them silently."""
    probe = subprocess.run(["git", "check-ignore", "-q", "results/runs/a-sweep.tar.xz"],
                           cwd=ROOT, check=False, capture_output=True)
    if probe.returncode == 128:  # Not a git checkout (an unpacked release): nothing to check.
      self.skipTest("not a git checkout")
    self.assertEqual(probe.returncode, 1, "results/runs/ is ignored by .gitignore")

  def grid(self, root):
    return sweep.grid(root, SCRIPTS, ["walker-walk"], ["ppo"], [0, 1, 2], [10], steps=1000)

  def test_only_finished_runs_are_archived_and_restored_they_are_skipped(self):
    root = pathlib.Path(self.create_tempdir().full_path)
    done, partial, torn = self.grid(root)
    write_run(done, last_step=1000, checkpoint_at=1000)
    write_run(partial, last_step=500, checkpoint_at=500)
    write_run(torn, last_step=1000)
    with open(torn.run_dir / "metrics.csv", "a") as f:
      f.write("12")  # Killed while writing a row: no record, though its rows reach 1000.
    self.assertEqual([sweep.status(r) for r in self.grid(root)], ["finished", "partial", "new"])
    out = root / "sweep.tar.xz"
    self.assertEqual(sweep.archive(self.grid(root), out), 1)
    elsewhere = pathlib.Path(self.create_tempdir().full_path)
    subprocess.run(["tar", "-xJf", str(out), "-C", str(elsewhere)], check=True)
    self.assertEqual(sorted(str(p.relative_to(elsewhere)) for p in elsewhere.rglob("*.*")), [
        "walker-walk/ppo-alpha10/seed0/config.json", "walker-walk/ppo-alpha10/seed0/metrics.csv"])
    restored = self.grid(elsewhere)
    self.assertEqual([sweep.status(r) for r in restored], ["finished", "new", "new"])
    self.assertEqual(sweep.reached_step(restored[0].run_dir), 1000)
    self.assertEqual((elsewhere / done.name / "metrics.csv").read_bytes(),
                     (done.run_dir / "metrics.csv").read_bytes())

  def test_a_record_short_of_its_steps_is_not_finished(self):
    root = pathlib.Path(self.create_tempdir().full_path)
    run = self.grid(root)[0]
    write_run(run, last_step=750)  # No checkpoint, and the metrics stop short.
    self.assertEqual(sweep.status(run), "new")
    self.assertEqual(sweep.archive([run], root / "a.tar.xz"), 0)

  def test_bad_archive_paths_are_one_line_and_leave_the_old_archive(self):
    root = pathlib.Path(self.create_tempdir().full_path)
    with self.assertRaisesRegex(UserError, "is a .tar.xz"):
      sweep.archive([], root / "a.zip")
    with self.assertRaisesRegex(UserError, "no such directory"):
      sweep.archive([], root / "missing" / "a.tar.xz")
    old = root / "a.tar.xz"
    old.write_bytes(b"the old archive")
    run = self.grid(root)[0]
    write_run(run, last_step=1000)
    full = OSError(errno.ENOSPC, "No space left on device")
    with mock.patch.object(tarfile.TarFile, "add", side_effect=full):
      with self.assertRaisesRegex(UserError, "cannot write the archive .No space left"):
        sweep.archive([run], old)
    self.assertEqual(old.read_bytes(), b"the old archive")
    self.assertEqual([p.name for p in root.iterdir() if p.name.startswith(".")], [])

if __name__ == "__main__":
  absltest.main()
