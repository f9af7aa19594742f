"""The discriminator D(s, a) = sigmoid(f(s, a)) and its training step.

One label convention everywhere: label 1 = the current policy, label 0 = the
reference data (failed experiences for rlff, expert demonstrations for pofd and gail). So D is
high where the policy's state-action pairs look unlike the reference: rlff rewards +log D
(move away from failure), pofd and gail reward -log D (move toward the expert).

Observations enter normalized by the agent's normalizer, so D sees the same scale as the
policy and the statistics need not be kept twice.
"""

import math

import torch
from torch import nn

from rlff.agent.networks import mlp

LOG_EPS = 1e-8  # log D is taken as log(D + eps): bounded below by log(eps) ~ -18.4.
METRICS = ("disc/loss", "disc/accuracy_policy", "disc/accuracy_reference",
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


class DiscriminatorTrainer:
  """Binary cross-entropy on minibatches drawn equally from the rollout (label 1) and the
  reference set (label 0), with two regularizers that keep D's output off its saturated ends,
  where log D is flat and carries no signal: a gradient penalty on interpolates (WGAN-GP's
  form, as DAC uses for imitation) and label smoothing (targets 1 - eps and eps, so the best D
  is eps-bounded: |logit| <= log((1 - eps) / eps))."""

  def __init__(self, discriminator: Discriminator, config, seed: int):
    self.discriminator = discriminator
    self.config = config
    # Fused, as the learner's: one ATen kernel whose sqrt is IEEE's on every processor.
    self.optimizer = torch.optim.Adam(discriminator.parameters(), lr=config.learning_rate,
                                      fused=True)
    self.generator = torch.Generator().manual_seed(seed + 17)

  def update(self, policy_obs, policy_act, ref_obs, ref_act) -> dict:
    """Trains on (normalized) policy and reference samples; returns disc/* metrics."""
    c, d = self.config, self.discriminator
    n_policy, n_ref = policy_obs.shape[0], ref_obs.shape[0]
    half = min(c.batch_size // 2, n_policy, n_ref)
    steps = max(1, math.ceil(n_policy / half)) * c.epochs
    losses = []
    for _ in range(steps):
      i = torch.randint(n_policy, (half,), generator=self.generator)
      j = torch.randint(n_ref, (half,), generator=self.generator)
      obs = torch.cat([policy_obs[i], ref_obs[j]])
      act = torch.cat([policy_act[i], ref_act[j]])
      eps = c.label_smoothing
      labels = torch.cat([torch.full((half,), 1.0 - eps), torch.full((half,), eps)])
      loss = nn.functional.binary_cross_entropy_with_logits(d.logits(obs, act), labels)
      if c.gradient_penalty > 0:
        loss = loss + c.gradient_penalty * self._gradient_penalty(obs[:half], act[:half],
                                                                  obs[half:], act[half:])
      self.optimizer.zero_grad(set_to_none=True)
      loss.backward()
      self.optimizer.step()
      losses.append(loss.detach())
    with torch.no_grad():
      on_policy = d.logits(policy_obs, policy_act) > 0
      on_ref = d.logits(ref_obs, ref_act) <= 0
    return {"disc/loss": torch.stack(losses).mean().item(),
            "disc/accuracy_policy": on_policy.float().mean().item(),
            "disc/accuracy_reference": on_ref.float().mean().item()}

  def _gradient_penalty(self, obs_a, act_a, obs_b, act_b) -> torch.Tensor:
    """E[(||grad_x f(x)|| - 1)^2] at random interpolates x of policy and reference pairs."""
    t = torch.rand(obs_a.shape[0], 1, generator=self.generator)
    d = self.discriminator
    act = None if d.state_only else t * act_a + (1 - t) * act_b
    x = d.inputs(t * obs_a + (1 - t) * obs_b, act)
    x.requires_grad_(True)
    (grad,) = torch.autograd.grad(self.discriminator.f(x).sum(), x, create_graph=True)
    return (grad.norm(dim=-1) - 1).square().mean()

  def save(self) -> dict:
    return {"discriminator": self.discriminator.state_dict(),
            "optimizer": self.optimizer.state_dict(), "generator": self.generator.get_state()}

  def restore(self, state: dict) -> None:
    self.discriminator.load_state_dict(state["discriminator"])
    self.optimizer.load_state_dict(state["optimizer"])
    self.generator.set_state(state["generator"])

