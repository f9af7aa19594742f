"""The compiled minibatch steps: the eager steps' math (PPO's, and a method's network's on its
own loss, D's gradient penalty included), Adam's state, exact continuation."""

import copy

import ml_collections
import torch
from absl.testing import absltest, parameterized
from torch import nn

from rlff.agent import adam_step, ppo
from rlff.agent.compiled_step import CompiledStep, LossStep
from rlff.agent.networks import Agent
from rlff.methods import aux_critic, discriminator
from rlff.training import layout

HYPER = {"clip_eps": 0.2, "value_coef": 0.5, "max_grad_norm": 0.5}


def _setup(seed=0, state_dependent_std=False, lr=3e-3):
  torch.manual_seed(seed)
  agent = Agent(3, 2, (16,), (16,), state_dependent_std=state_dependent_std, init_log_std=-0.5)
  optimizer = torch.optim.Adam(agent.parameters(), lr=lr, eps=1e-5, fused=True)
  n = 64
  obs = torch.randn(n, 3)
  with torch.no_grad():
    dist = agent.distribution(obs)
    action = dist.sample()
  batch = {"observation": obs, "action": action,
           "log_prob": dist.log_prob(action).sum(-1), "advantage": action[:, 0].clone(),
           "return": obs[:, 0] * 2.0}
  return agent, optimizer, batch


def _update(agent, optimizer, batch, step, entropy_coef=0.0, epochs=2, seed=0):
  return ppo.update(agent, optimizer, batch, epochs=epochs, num_minibatches=2,
                    entropy_coef=entropy_coef, generator=torch.Generator().manual_seed(seed),
                    step=step, **HYPER)


@absltest.skipUnless(layout.has_compiler(), "torch.compile needs a C++ compiler")
class CompiledStepTest(parameterized.TestCase):

  @parameterized.named_parameters(("plain", 0.0, False),
                                  ("entropy_bonus_state_dependent_std", 0.01, True))
  def test_it_takes_the_eager_steps(self, entropy_coef, state_dependent_std):
    eager = _setup(state_dependent_std=state_dependent_std)
    compiled = _setup(state_dependent_std=state_dependent_std)
    expected = _update(*eager, ppo.autograd_step, entropy_coef)
    got = _update(*compiled, CompiledStep(), entropy_coef)
    for name in ("loss/policy", "loss/value", "ppo/approx_kl"):
      self.assertAlmostEqual(got[name], expected[name], places=5, msg=name)
    for a, b in zip(eager[0].parameters(), compiled[0].parameters()):
      torch.testing.assert_close(b, a, rtol=1e-4, atol=1e-5)
      for moment in ("exp_avg", "exp_avg_sq"):
        torch.testing.assert_close(compiled[1].state[b][moment], eager[1].state[a][moment],
                                   rtol=1e-4, atol=1e-7)

  def test_the_optimizer_state_is_adams_and_either_step_continues_it(self):
    agent, optimizer, batch = _setup()
    _update(agent, optimizer, batch, CompiledStep())
    reference = _setup()
    _update(*reference, ppo.autograd_step)
    state, expected = optimizer.state_dict(), reference[1].state_dict()
    self.assertEqual(state["param_groups"], expected["param_groups"])
    for got, want in zip(state["state"].values(), expected["state"].values()):
      self.assertEqual({k: (v.dtype, v.shape) for k, v in got.items()},
                       {k: (v.dtype, v.shape) for k, v in want.items()})
      self.assertEqual(got["step"].item(), 4.0)
    _update(agent, optimizer, batch, ppo.autograd_step, seed=1)  # Eager goes on from it.
    self.assertEqual(next(iter(optimizer.state.values()))["step"].item(), 8.0)

  def test_a_restored_checkpoint_continues_exactly(self):
    agent, optimizer, batch = _setup()
    step = CompiledStep()
    _update(agent, optimizer, batch, step)
    saved = copy.deepcopy({"agent": agent.state_dict(), "optimizer": optimizer.state_dict()})
    _update(agent, optimizer, batch, step, seed=1)
    restored_agent, restored_optimizer, _ = _setup(seed=5)  # Other weights, no Adam state.
    restored_agent.load_state_dict(saved["agent"])
    restored_optimizer.load_state_dict(saved["optimizer"])
    _update(restored_agent, restored_optimizer, batch, CompiledStep(), seed=1)
    for a, b in zip(agent.parameters(), restored_agent.parameters()):
      torch.testing.assert_close(b, a, rtol=0, atol=0)

  def test_the_learning_rate_is_an_input_not_a_constant(self):
    agent, optimizer, batch = _setup()
    step = CompiledStep()
    _update(agent, optimizer, batch, step, epochs=1)
    before = [p.detach().clone() for p in agent.parameters()]
    optimizer.param_groups[0]["lr"] = 0.0  # An annealed schedule's end.
    with torch.compiler.set_stance("fail_on_recompile"):
      _update(agent, optimizer, batch, step, epochs=1)
    for a, b in zip(before, agent.parameters()):
      torch.testing.assert_close(b, a, rtol=0, atol=0)

  def test_other_optimizers_are_refused(self):
    agent, _, batch = _setup()
    with self.assertRaisesRegex(ValueError, "implements Adam"):
      _update(agent, torch.optim.SGD(agent.parameters(), lr=0.1), batch, CompiledStep())


def _d_loss(d, obs, act, labels, t):
  return discriminator.loss(d, obs, act, labels, t, gradient_penalty=10.0)


@absltest.skipUnless(layout.has_compiler(), "torch.compile needs a C++ compiler")
class LossStepTest(parameterized.TestCase):

  @parameterized.named_parameters(("discriminator_with_its_gradient_penalty", "d"),
                                  ("aux_critic_clipped", "aux"))
  def test_it_takes_the_eager_steps(self, which):
    def setup():
      torch.manual_seed(0)
      if which == "d":
        net = discriminator.Discriminator(3, 2, (16, 16))
        inputs = (torch.randn(32, 3), torch.randn(32, 2), torch.cat([torch.ones(16),
                                                                     torch.zeros(16)]),
                  torch.rand(16, 1))
        return net, _d_loss, None, inputs
      net = nn.Sequential(nn.Linear(3, 16), nn.Tanh(), nn.Linear(16, 1))
      return net, aux_critic.loss, 0.5, (torch.randn(32, 3), 5 * torch.randn(32))

    results = []
    for make in (adam_step.eager, LossStep):
      net, loss, clip, inputs = setup()
      optimizer = torch.optim.Adam(net.parameters(), lr=1e-2, fused=True)
      step = make(loss, clip)
      losses = [float(step(net, optimizer, *inputs)) for _ in range(5)]
      results.append((losses, [p.detach() for p in net.parameters()]))
    (eager_losses, eager_weights), (losses, weights) = results
    for got, want in zip(losses, eager_losses):
      self.assertAlmostEqual(got, want, places=4)
    for got, want in zip(weights, eager_weights):
      torch.testing.assert_close(got, want, rtol=1e-4, atol=1e-5)

  def test_its_evaluation_is_the_eager_one_and_compiles_once_for_any_number_of_rows(self):
    from rlff.methods import sil
    torch.manual_seed(0)
    agent = Agent(3, 2, (16,), (16,))
    eager, compiled = (make.evaluate(sil.positive_advantage) for make in (adam_step.eager,
                                                                         LossStep))
    torch._dynamo.utils.counters.clear()
    for rows in (5, 17, 300):
      obs, returns = 3 * torch.randn(rows, 3), torch.randn(rows)
      got = compiled(agent, obs, returns)
      self.assertFalse(got.requires_grad)
      torch.testing.assert_close(got, eager(agent, obs, returns), rtol=1e-5, atol=1e-6)
    self.assertEqual(torch._dynamo.utils.counters["stats"]["unique_graphs"], 1)

  @parameterized.parameters(False, True)
  def test_the_discriminators_pass_is_the_eager_one_for_any_number_of_rows(self, state_only):
    torch.manual_seed(0)
    config = ml_collections.ConfigDict({"learning_rate": 1e-3, "gradient_penalty": 0.0})
    nets = [discriminator.Discriminator(3, 2, (16, 16), state_only=state_only)
            for _ in range(2)]
    nets[1].load_state_dict(nets[0].state_dict())
    eager, compiled = (discriminator.DiscriminatorTrainer(net, config, 0, loss_step=make)
                       for net, make in zip(nets, (adam_step.eager, LossStep)))
    torch._dynamo.utils.counters.clear()
    for rows in (5, 17, 300):
      obs, act = 3 * torch.randn(rows, 3), torch.randn(rows, 2)
      got = compiled.logits(obs, act)
      self.assertFalse(got.requires_grad)
      torch.testing.assert_close(got, eager.logits(obs, act), rtol=1e-5, atol=1e-6)
      if state_only:  # The reward's log D(s') has no action to give.
        torch.testing.assert_close(compiled.logits(obs, None), got, rtol=0, atol=0)
      with torch.no_grad():
        torch.testing.assert_close(eager.logits(obs, act), nets[0].logits(obs, act),
                                   rtol=0, atol=0)
    self.assertEqual(torch._dynamo.utils.counters["stats"]["unique_graphs"], 1)


if __name__ == "__main__":
  absltest.main()
