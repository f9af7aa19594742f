"""The Ray runtime and the Ray sweep backend, on a local Ray instance."""

import dataclasses
import os
import pathlib
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from unittest import mock

import ray
import torch
from absl.testing import absltest

from rlff.training import checkpoint
from rlff.sweeps import sweep
from rlff.errors import UserError
from rlff.training.build import actor_plan
from rlff.training.train import train
from rlff.runtime import ray_runtime
from tests.helpers import EAGER, read_metrics, tiny_config

ROOT = pathlib.Path(__file__).resolve().parents[2]


def setUpModule():
  ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, configure_logging=False)


def tearDownModule():
  ray.shutdown()


def config(kind, **overrides):
  return tiny_config(**{"runtime.kind": kind, "runtime.num_actors": 2,
                        "checkpoint.every_steps": 0, **overrides})


def kill_a_ray_actor() -> None:
  names = [a["name"] for a in ray.util.list_named_actors(all_namespaces=True)
           if a["name"].startswith(ray_runtime.ACTOR_NAME_PREFIX)]
  ray.kill(ray.get_actor(sorted(names)[-1]), no_restart=True)


def stalling(recipe, stall_on: int):
  """`recipe`, whose actor sleeps far past any timeout in its `stall_on`-th collect (a stuck
  simulator, a node that stops answering). Local, so Ray pickles it by value."""
  def make():
    actor = recipe()
    unroll, calls = actor.unroll, []

    def slow_unroll(rollout):
      calls.append(1)
      if len(calls) == stall_on:
        time.sleep(3600)
      return unroll(rollout)
    actor.unroll = slow_unroll
    return actor
  return make


def actor_states(run_dir):
  return checkpoint.load(checkpoint.latest(pathlib.Path(run_dir) / "checkpoints"))["actors"]


class RayRuntimeTest(absltest.TestCase):

  @classmethod
  def setUpClass(cls):
    super().setUpClass()
    cls.processes = tempfile.mkdtemp(prefix="rlff-processes-")
    train(config("processes"), cls.processes, tensorboard=False)

  @classmethod
  def tearDownClass(cls):
    shutil.rmtree(cls.processes, ignore_errors=True)
    super().tearDownClass()

  def test_same_samples_and_losses_as_local_processes(self):
    run_dir = self.create_tempdir().full_path
    train(config("ray"), run_dir, tensorboard=False)
    self.assertEqual(read_metrics(run_dir), read_metrics(self.processes))
    expected = actor_states(self.processes)
    for got, want in zip(actor_states(run_dir), expected, strict=True):
      for key in ("obs", "dense_return", "length"):
        torch.testing.assert_close(got[key], want[key], rtol=0, atol=0)
      self.assertEqual(got["rngs"], want["rngs"])

  def test_with_policy_lag_the_same_samples_as_the_in_process_runtime(self):
    lag = {"runtime.policy_lag": 1}
    remote, local = self.create_tempdir().full_path, self.create_tempdir().full_path
    train(config("ray", **lag), remote, tensorboard=False)
    train(config("inprocess", **lag), local, tensorboard=False)
    self.assertEqual(read_metrics(remote), read_metrics(local))

  def test_first_rollouts_are_identical(self):
    from rlff.training.build import env_specs, make_agent
    c = config("ray")
    plan = actor_plan(c, *env_specs(c.task))
    variables = make_agent(c, *env_specs(c.task)).policy_variables()
    from rlff.runtime import make_runtime
    with make_runtime("ray", plan) as a, make_runtime("processes", plan) as b:
      for _ in range(2):
        x, y = a.collect(variables), b.collect(variables)
        for key in ("observation", "action", "log_prob", "reward", "dense_reward", "last"):
          self.assertTrue((getattr(x, key) == getattr(y, key)).all(), key)
        self.assertEqual(x.episodes, y.episodes)

  def test_a_killed_actor_is_restarted(self):
    run_dir = self.create_tempdir().full_path
    with self.assertLogs("absl", "WARNING") as logs:
      result = train(config("ray"), run_dir, tensorboard=False,
                     callback=lambda row: row["iteration"] == 2 and kill_a_ray_actor())
    self.assertEqual(result["step"], 768)
    self.assertTrue(any("died (" in line and "restart 1 of 3" in line for line in logs.output),
                    logs.output)
    self.assertEqual(read_metrics(run_dir), read_metrics(self.processes))

  def test_a_stalled_actor_is_ended_within_the_timeout_and_collects_the_same(self):
    from rlff.training.build import env_specs, make_agent
    from rlff.runtime import make_runtime
    c = config("ray")
    plan = actor_plan(c, *env_specs(c.task))
    stalled = dataclasses.replace(plan, recipes=(plan.recipes[0],
                                                   stalling(plan.recipes[1], stall_on=3)))
    variables = make_agent(c, *env_specs(c.task)).policy_variables()
    with make_runtime("ray", stalled, max_restarts=3, actor_timeout_s=3.0) as a, \
        make_runtime("processes", plan) as b:
      with self.assertLogs("absl", "WARNING") as logs:
        for _ in range(4):
          start = time.monotonic()
          x, y = a.collect(variables), b.collect(variables)
          # Far less than the stall: the actor was ended, not waited for (a new Ray actor takes
          # seconds to start, more on a loaded machine).
          self.assertLess(time.monotonic() - start, 300)
          for key in ("observation", "action", "log_prob", "reward", "dense_reward", "last"):
            self.assertTrue((getattr(x, key) == getattr(y, key)).all(), key)
          self.assertEqual(x.episodes, y.episodes)
    self.assertIn("gave no answer to collect within 3 s (runtime.actor_timeout_s); ended it "
                  "with ray.kill; restarting it from its state at the start of this iteration "
                  "(restart 1 of 3)", "\n".join(logs.output))

  def test_past_the_limit_the_run_stops_with_a_checkpoint(self):
    run_dir = self.create_tempdir().full_path
    with self.assertRaisesRegex(UserError, r"0 actor restarts allowed per run.*stopped at step "
                                r"384 with a checkpoint"):
      train(config("ray", **{"runtime.max_restarts": 0}), run_dir, tensorboard=False,
            callback=lambda row: row["iteration"] == 3 and kill_a_ray_actor())
    self.assertEqual(checkpoint.load(checkpoint.latest(pathlib.Path(run_dir) / "checkpoints"))
                     ["progress"]["step"], 384)

  def test_missing_ray_is_one_clear_error(self):
    with mock.patch.dict(sys.modules, {"ray": None}):
      with self.assertRaisesRegex(UserError,
                                  r"runtime.kind=ray needs Ray: pip install -e .\[ray\]"):
        ray_runtime.import_ray()


def sweep_command(root, *args):
  return [sys.executable, str(ROOT / "launch" / "sweep.py"), "--backend=ray", f"--root={root}",
          "--tasks=cartpole-balance", "--methods=ppo", "--seeds=0,1", "--alphas=1",
          "--actors_per_run=1", "--set=runtime.kind=inprocess", "--set=ppo.num_envs=4",
          "--set=ppo.unroll_length=64", "--set=eval.episodes=1", EAGER, *args]


def free_loopback_port() -> int:
  """A port on the loopback where nothing listens (bound, then closed)."""
  import socket
  with socket.socket() as s:
    s.bind(("127.0.0.1", 0))
    return s.getsockname()[1]


class RayConnectionTest(absltest.TestCase):
  """A wrong address ends within the stated time in one line naming it and the setting."""

  def test_addresses_that_name_a_host_and_port(self):
    self.assertEqual(ray_runtime.host_and_port("10.0.0.5:6379"), ("10.0.0.5", 6379))
    self.assertEqual(ray_runtime.host_and_port("ray://head:10001"), ("head", 10001))
    self.assertIsNone(ray_runtime.host_and_port("auto"))
    self.assertIsNone(ray_runtime.host_and_port(""))

  def test_nothing_listening_is_one_line_within_the_bound(self):
    address = f"127.0.0.1:{free_loopback_port()}"
    start = time.monotonic()
    # As a process that has not joined a cluster yet (this module's tests share one).
    with mock.patch.object(ray, "is_initialized", return_value=False), \
         mock.patch.object(ray, "init") as init, \
         self.assertRaisesRegex(UserError, rf"^cannot reach the Ray cluster at {address}: "
                                r"nothing answered .* runtime.connect_timeout_s$"):
      ray_runtime.connect(address, timeout_s=2.0)
    self.assertLess(time.monotonic() - start, 10.0)
    init.assert_not_called()

  def test_a_run_given_a_wrong_address_stops_in_one_line(self):
    address = f"127.0.0.1:{free_loopback_port()}"
    run_dir = tempfile.mkdtemp()
    start = time.monotonic()
    result = subprocess.run(
        [sys.executable, "launch/run.py",
         "--config=configs/base.py:task=cartpole-balance,method=ppo",
         "--config.runtime.kind=ray", f"--config.runtime.address={address}",
         "--config.runtime.connect_timeout_s=2", "--config.runtime.compiled_update=false",
         f"--run_dir={run_dir}/run"],
        cwd=pathlib.Path(__file__).resolve().parents[2], capture_output=True, text=True,
        timeout=120)
    self.assertEqual(result.returncode, 2, result.stderr[-2000:])
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    self.assertIn(f"cannot reach the Ray cluster at {address}", lines[-1])
    self.assertNotIn("Traceback", result.stderr)
    self.assertLess(time.monotonic() - start, 100.0)


class RaySweepTest(absltest.TestCase):

  def test_sigterm_stops_the_runs_with_checkpoints(self):
    """On a running cluster (this module's), as on a real one; the two-run sweep starts its
    own local instance first."""
    root = self.create_tempdir().full_path
    address = ray.get_runtime_context().gcs_address
    command = sweep_command(root, "--steps=2000000", "--set=checkpoint.every_steps=256",
                            f"--address={address}")
    proc = subprocess.Popen(command,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT,
                            env={**os.environ, "RAY_ADDRESS": ""})
    run_dir = f"{root}/cartpole-balance/ppo-alpha1/seed0"
    deadline = time.time() + 120
    while time.time() < deadline and (sweep.checkpoint_step(run_dir) or 0) < 512:
      time.sleep(0.1)
    proc.send_signal(signal.SIGTERM)
    out, _ = proc.communicate(timeout=120)
    self.assertEqual(proc.returncode, 1, out)
    self.assertRegex(out, r"stopped +cartpole-balance/ppo-alpha1/seed0  at step \d+; run the "
                          "sweep again to resume")
    self.assertIn("sweep: 2 stopped", out)
    self.assertEqual(int(read_metrics(run_dir)[-1]["step"]), sweep.checkpoint_step(run_dir))

  def test_two_run_sweep(self):
    root = self.create_tempdir().full_path
    command = sweep_command(root, "--steps=512")
    result = subprocess.run(command, capture_output=True, text=True, timeout=300, cwd=ROOT,
                            env={**os.environ, "RAY_ADDRESS": ""})
    self.assertEqual(result.returncode, 0, result.stdout + result.stderr)
    self.assertRegex(result.stdout, r"done +cartpole-balance/ppo-alpha1/seed0  eval return")
    self.assertRegex(result.stdout, r"done +cartpole-balance/ppo-alpha1/seed1  eval return")
    self.assertIn("sweep: 2 done", result.stdout)
    # Again, on this module's cluster: a sweep of finished runs skips them all.
    address = ray.get_runtime_context().gcs_address
    again = subprocess.run([*command, f"--address={address}"], capture_output=True, text=True,
                           timeout=300, cwd=ROOT, env={**os.environ, "RAY_ADDRESS": ""})
    self.assertIn("sweep: 2 skipped", again.stdout)
    self.assertEqual(len(read_metrics(f"{root}/cartpole-balance/ppo-alpha1/seed1")), 2)


if __name__ == "__main__":
  absltest.main()
