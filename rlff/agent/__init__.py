"""The agent: networks, PPO (GAE, losses, update), the rollout format, the actor that fills
rollouts, the learner that turns them into updates, and whole episodes of a fixed policy."""
