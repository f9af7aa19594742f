"""PPO (Schulman et al. 2017): return scaling and the clipped update (GAE is rlff.agent.gae).

Everything here is a pure function of arrays and an Agent; the learner decides when to call it.
"""

import numpy as np
import torch


class RunningMoments:
  """Mean and variance of every value added (parallel Welford in float64, from CleanRL's prior
  of mean 0, variance 1 and weight 1e-4)."""

  def __init__(self, eps: float = 1e-8):
    self.mean, self.var, self.count, self.eps = 0.0, 1.0, 1e-4, eps

  def add(self, values: np.ndarray) -> None:
    n, batch_mean, batch_var = values.size, values.mean(), values.var()
    total = self.count + n
    delta = batch_mean - self.mean
    self.mean += delta * n / total
    self.var = (self.var * self.count + batch_var * n + delta**2 * self.count * n / total) / total
    self.count = total

  @property
  def std(self) -> float:
    return float(np.sqrt(self.var + self.eps))

  def save(self) -> dict:
    return {"mean": self.mean, "var": self.var, "count": self.count}

  def restore(self, state: dict) -> None:
    self.mean, self.var, self.count = (float(state[k]) for k in ("mean", "var", "count"))


class ReturnScaler:
  """Divides rewards by the running std of the discounted return (CleanRL's NormalizeReward).

  PPO's value loss and advantage scale depend on the reward's units; this makes one set of
  hyperparameters work across tasks and across alpha (a sparse reward is alpha times larger).
  """

  def __init__(self, num_envs: int, gamma: float, eps: float = 1e-8):
    self.gamma = gamma
    self.ret = np.zeros(num_envs)
    self.moments = RunningMoments(eps)

  def __call__(self, reward: np.ndarray, last: np.ndarray) -> np.ndarray:
    returns = np.empty(reward.shape)
    for t in range(reward.shape[0]):
      self.ret = self.ret * self.gamma + reward[t]
      returns[t] = self.ret
      self.ret = self.ret * (1.0 - last[t])
    self.moments.add(returns)
    return (reward / self.scale).astype(np.float32)

  @property
  def scale(self) -> float:
    """What rewards are divided by, i.e. the factor from the critic's units to the reward's."""
    return self.moments.std

  def save(self) -> dict:
    return {"ret": torch.from_numpy(self.ret.copy()), **self.moments.save()}

  def restore(self, state: dict) -> None:
    self.ret = state["ret"].numpy().astype(np.float64)
    self.moments.restore(state)


def explained_variance(prediction: np.ndarray, target: np.ndarray) -> float:
  var = np.var(target)
  return float("nan") if var == 0 else float(1.0 - np.var(target - prediction) / var)


def minibatch_loss(agent, obs, action, old_log_prob, adv, ret, clip_eps: float,
                   value_coef: float, entropy_coef: float):
  """(L, its policy term, its value term) on one minibatch, advantages normalized in it:

    L = -E[min(rho A, clip(rho, 1-eps, 1+eps) A)] + c_v E[(V - R)^2 / 2] - c_H H(pi)
  """
  ratio = torch.exp(agent.log_prob_normalized(obs, action) - old_log_prob)
  adv = (adv - adv.mean()) / (adv.std() + 1e-8)
  policy_loss = torch.max(-adv * ratio,
                          -adv * torch.clamp(ratio, 1 - clip_eps, 1 + clip_eps)).mean()
  value_loss = 0.5 * (agent.value_normalized(obs) - ret).square().mean()
  loss = policy_loss + value_coef * value_loss
  if entropy_coef:  # Skipped at 0 (ppo's default): the same update, fewer ops to run back.
    loss = loss - entropy_coef * agent.entropy(obs)
  return loss, policy_loss, value_loss


def autograd_step(agent, optimizer: torch.optim.Optimizer, obs, action, old_log_prob, adv, ret,
                  *, clip_eps: float, value_coef: float, entropy_coef: float,
                  max_grad_norm: float) -> tuple[torch.Tensor, torch.Tensor]:
  """One gradient step on `minibatch_loss`: backward, the global-norm clip, the optimizer.
  Returns (policy term, value term), detached. rlff/agent/compiled_step.py is the same step
  compiled into one graph."""
  loss, policy_loss, value_loss = minibatch_loss(agent, obs, action, old_log_prob, adv, ret,
                                                 clip_eps, value_coef, entropy_coef)
  optimizer.zero_grad(set_to_none=True)
  loss.backward()
  torch.nn.utils.clip_grad_norm_(agent.parameters(), max_grad_norm, foreach=True)
  optimizer.step()
  return policy_loss.detach(), value_loss.detach()


def update(agent, optimizer: torch.optim.Optimizer, batch: dict, *, epochs: int,
           num_minibatches: int, clip_eps: float, value_coef: float, entropy_coef: float,
           max_grad_norm: float, generator: torch.Generator, step=autograd_step) -> dict:
  """Clipped-surrogate PPO epochs over flat [N] tensors `observation, action, log_prob,
  advantage, return`, each minibatch one `step` (`autograd_step`'s signature).

  The loop is the learner's hot path, so it launches as few tensor ops as it can: the
  normalizer is fixed during the update (the learner updates it afterwards), so observations
  are normalized once; the minibatch is one gather from a packed tensor (`index_select`, one
  op where indexing with the same rows is several); `ppo/approx_kl` and
  `ppo/clip_fraction` are measured once, on the whole batch, after the last epoch (the KL
  estimate E[(rho - 1) - log rho] between the acting and the updated policy).
  """
  with torch.no_grad():
    observation = agent.normalizer(batch["observation"])
    obs_dim, act_dim = observation.shape[1], batch["action"].shape[1]
    packed = torch.cat([observation, batch["action"], batch["log_prob"][:, None],
                        batch["advantage"][:, None], batch["return"][:, None]], dim=1)
  n = packed.shape[0]
  size = n // num_minibatches
  policy_losses, value_losses = [], []
  for _ in range(epochs):
    order = torch.randperm(n, generator=generator)
    for k in range(num_minibatches):
      minibatch = packed.index_select(0, order[k * size:(k + 1) * size])
      policy_loss, value_loss = step(
          agent, optimizer, minibatch[:, :obs_dim], minibatch[:, obs_dim:obs_dim + act_dim],
          minibatch[:, -3], minibatch[:, -2], minibatch[:, -1], clip_eps=clip_eps,
          value_coef=value_coef, entropy_coef=entropy_coef, max_grad_norm=max_grad_norm)
      policy_losses.append(policy_loss)
      value_losses.append(value_loss)
  return update_metrics(agent, batch, observation, torch.stack(policy_losses).mean().item(),
                        torch.stack(value_losses).mean().item(), clip_eps)


@torch.no_grad()
def update_metrics(agent, batch: dict, observation: torch.Tensor, policy_loss: float,
                   value_loss: float, clip_eps: float) -> dict:
  """The update's metrics: its mean losses, and on the whole batch after the last epoch the KL
  estimate E[(rho - 1) - log rho] between the acting and the updated policy."""
  log_ratio = agent.log_prob_normalized(observation, batch["action"]) - batch["log_prob"]
  ratio = log_ratio.exp()
  return {"loss/policy": policy_loss, "loss/value": value_loss,
          "loss/entropy": agent.entropy(observation).item(),
          "ppo/approx_kl": ((ratio - 1) - log_ratio).mean().item(),
          "ppo/clip_fraction": ((ratio - 1).abs() > clip_eps).float().mean().item()}
