"""The discriminator D(s, a) = sigmoid(f(s, a)) and its training step.

One label convention everywhere: label 1 = the current policy, label 0 = the
reference data (failed experiences for rlff, expert demonstrations for pofd and gail). So D is
high where the policy's state-action pairs look unlike the reference: rlff rewards +log D
(move away from failure), pofd and gail reward -log D (move toward the expert).

Observations enter normalized by the agent's normalizer, so D sees the same scale as the
policy and the statistics need not be kept twice.
"""

import functools
import math

import torch
from torch import nn

from rlff.agent import adam_step
from rlff.agent.networks import mlp

LOG_EPS = 1e-8  # log D is taken as log(D + eps): bounded below by log(eps) ~ -18.4.
METRICS = ("disc/loss", "disc/accuracy_policy", "disc/accuracy_reference",
           "disc/heldout_accuracy_policy", "disc/heldout_accuracy_reference",
           "disc/log_d_p10", "disc/log_d_p50", "disc/log_d_p90")  # log D on policy samples.


class Discriminator(nn.Module):
  """`state_only`: D(s), blind to the action. The paper's failures are expert states with
  uniform random actions, which D(s, a) separates by how random the action is, learning
  nothing of the task; D(s) must separate where the policy goes from where failures went (and
  gives the potential Phi(s) = lambda1 log D(s) of the potential-based failure term)."""

  def __init__(self, obs_dim: int, act_dim: int, hidden, activation: str = "tanh",
               state_only: bool = False):
    super().__init__()
    self.state_only = state_only
    self.f = mlp([obs_dim + (0 if state_only else act_dim), *hidden, 1], activation,
                 out_gain=1.0)

  def inputs(self, norm_obs: torch.Tensor, action: torch.Tensor | None) -> torch.Tensor:
    return norm_obs if self.state_only else torch.cat([norm_obs, action], dim=-1)

  def logits(self, norm_obs: torch.Tensor, action: torch.Tensor | None) -> torch.Tensor:
    return self.f(self.inputs(norm_obs, action)).squeeze(-1)

  def log_d(self, norm_obs: torch.Tensor, action: torch.Tensor | None) -> torch.Tensor:
    """log(D(s, a) + eps), clamped away from -inf."""
    return log_d_of(self.logits(norm_obs, action))


def log_d_of(logits: torch.Tensor) -> torch.Tensor:
  """log(D + eps) from D's logits, for a caller that needs both from one forward pass."""
  return torch.log(torch.sigmoid(logits) + LOG_EPS)


def loss(d: Discriminator, obs, act, labels, t, gradient_penalty: float) -> torch.Tensor:
  """Binary cross-entropy of D's logits on a minibatch whose first half is the policy's pairs
  and second half the reference's, plus the gradient penalty at their interpolates
  x = t x_policy + (1 - t) x_reference:

    L = BCE(f(x), labels) + gradient_penalty E[(||grad_x f(x)|| - 1)^2]

  The input gradient is torch.func.grad's, which backpropagates (eager) and compiles alike.
  """
  value = nn.functional.binary_cross_entropy_with_logits(d.logits(obs, act), labels)
  if gradient_penalty > 0:
    half = obs.shape[0] // 2
    mix = lambda a, b: t * a + (1 - t) * b  # noqa: E731
    x = d.inputs(mix(obs[:half], obs[half:]),
                 None if d.state_only else mix(act[:half], act[half:]))
    grad = torch.func.grad(lambda x: d.f(x).sum())(x)
    value = value + gradient_penalty * (grad.norm(dim=-1) - 1).square().mean()
  return value


class DiscriminatorTrainer:
  """`loss` on minibatches drawn equally from the rollout (label 1) and the reference set
  (label 0), with two regularizers that keep D's output off its saturated ends, where log D
  is flat and carries no signal: the gradient penalty on interpolates (WGAN-GP's form, as DAC
  uses for imitation) and label smoothing (targets 1 - eps and eps, so the best D is
  eps-bounded: |logit| <= log((1 - eps) / eps)).

  `loss_step` makes the optimizer's step on the loss (rlff.agent.adam_step.eager, or the
  build's compiled one); a compiled step is for one shape, so a minibatch smaller than the
  configured one (a reference set still filling) takes the eager step, the same math. Its
  `evaluate` makes `logits`, D's pass without gradients over whole sets (its accuracies and
  the reward's log D): eager, the same digits as `Discriminator.logits` under no_grad, or one
  fused graph where the build compiles, since eager `tanh` over a rollout is most of that
  pass on some CPU builds."""

  def __init__(self, discriminator: Discriminator, config, seed: int,
               loss_step=adam_step.eager):
    self.discriminator = discriminator
    self.config = config
    # Fused, as the learner's: one ATen kernel whose sqrt is IEEE's on every processor.
    self.optimizer = torch.optim.Adam(discriminator.parameters(), lr=config.learning_rate,
                                      fused=True)
    self.generator = torch.Generator().manual_seed(seed + 17)
    objective = functools.partial(loss, gradient_penalty=config.gradient_penalty)
    self._step, self._eager_step = loss_step(objective), adam_step.eager(objective)
    self._logits = loss_step.evaluate(Discriminator.logits)

  def logits(self, norm_obs: torch.Tensor, action: torch.Tensor | None) -> torch.Tensor:
    """f(s, a) on (normalized) rows without gradients, for any number of rows; a state-only D
    is handed no action, so that its compiled pass is one graph whether a caller has one."""
    d = self.discriminator
    return self._logits(d, norm_obs, None if d.state_only else action)

  def update(self, policy_obs, policy_act, ref_obs, ref_act) -> dict:
    """Trains on (normalized) policy and reference samples; returns disc/* metrics."""
    c, d = self.config, self.discriminator
    n_policy, n_ref = policy_obs.shape[0], ref_obs.shape[0]
    half = min(c.batch_size // 2, n_policy, n_ref)
    step = self._step if half == c.batch_size // 2 else self._eager_step
    steps = max(1, math.ceil(n_policy / half)) * c.epochs
    eps = c.label_smoothing
    labels = torch.cat([torch.full((half,), 1.0 - eps), torch.full((half,), eps)])
    no_t = torch.zeros(half, 1)
    losses = []
    for _ in range(steps):
      i = torch.randint(n_policy, (half,), generator=self.generator)
      j = torch.randint(n_ref, (half,), generator=self.generator)
      t = torch.rand(half, 1, generator=self.generator) if c.gradient_penalty > 0 else no_t
      losses.append(step(d, self.optimizer, torch.cat([policy_obs[i], ref_obs[j]]),
                         torch.cat([policy_act[i], ref_act[j]]), labels, t))
    on_policy = self.logits(policy_obs, policy_act) > 0
    on_ref = self.logits(ref_obs, ref_act) <= 0
    return {"disc/loss": torch.stack(losses).mean().item(),
            "disc/accuracy_policy": on_policy.float().mean().item(),
            "disc/accuracy_reference": on_ref.float().mean().item()}

  def heldout_accuracy(self, policy=None, reference=None) -> dict:
    """D's accuracy, before its update, on (normalized observations, actions) of a class it
    has not trained on yet: `policy` (label 1) and `reference` (label 0), either None or empty
    where there are none (its metric is then left out). disc/accuracy_* are measured on the
    samples D was just trained on, which flatter it."""
    metrics = {}
    for name, pair, label in (("policy", policy, True), ("reference", reference, False)):
      if pair is not None and pair[0].shape[0] > 0:
        right = (self.logits(*pair) > 0) == label
        metrics[f"disc/heldout_accuracy_{name}"] = right.float().mean().item()
    return metrics

  def save(self) -> dict:
    return {"discriminator": self.discriminator.state_dict(),
            "optimizer": self.optimizer.state_dict(), "generator": self.generator.get_state()}

  def restore(self, state: dict) -> None:
    self.discriminator.load_state_dict(state["discriminator"])
    self.optimizer.load_state_dict(state["optimizer"])
    self.generator.set_state(state["generator"])

