"""config.ppo and config.network: the PPO core and the networks every method shares, each knob
declared once (rlff.fields.Field): the base config's groups, their checks and what an older
run's stored config reads as come from here. What ties fields together (the minibatches must
divide the batch) is checked in rlff/training/config.py."""

from rlff.fields import Field

ACTIVATIONS = ("tanh", "relu", "elu")  # networks.ACTIVATIONS' keys (a test holds them equal).

PPO = {
    "num_envs": Field(32, "Environments stepped in lockstep across all actors.", low=1,
                      integer=True),
    "unroll_length": Field(128, "Steps per environment per iteration; batch = num_envs x this.",
                           low=1, integer=True),
    "epochs": Field(10, "Passes over each batch.", low=1, integer=True),
    "num_minibatches": Field(4, "Minibatches per pass (1024 samples at the defaults).", low=1,
                             integer=True),
    "learning_rate": Field(1e-3, "Adam, annealed linearly to 0 over the run when anneal_lr.",
                           low=0, low_open=True),
    "anneal_lr": Field(True, "Linear decay of the learning rate to 0 at the last iteration."),
    "gamma": Field(0.99, "Discount.", low=0, high=1, low_open=True),
    "gae_lambda": Field(0.95, "GAE lambda.", low=0, high=1),
    "clip_eps": Field(0.2, "Surrogate clipping range.", low=0, low_open=True),
    "entropy_coef": Field(None, "Entropy bonus (the paper's -H(pi) term); unset = the method's "
                          "own (registry: rlff 0.01, the others 0).", low=0, unset=float),
    "value_coef": Field(0.5, "Weight of the value loss.", low=0),
    "max_grad_norm": Field(0.5, "Global gradient-norm clip.", low=0, low_open=True),
    "scale_rewards": Field(True, "Divide the env reward by the running std of the return."),
    "scale_after_shaping": Field(False, "Scale r' instead: the method's terms then meet the env "
                                 "reward in its own units, as in the paper's Eq. 4."),
}

NETWORK = {
    "policy_hidden": Field((64, 64), "Policy mean MLP."),
    "value_hidden": Field((64, 64), "Separate value MLP."),
    "activation": Field("tanh", "In both MLPs.", choices=ACTIVATIONS),
    "init_log_std": Field(-0.5, "Log std at the start (sigma 0.61)."),
    "state_dependent_std": Field(False, "True: log std = init + a second head of the policy MLP "
                                 "(bounded); false: one parameter per action dimension."),
    "normalize_observations": Field(True, "Running mean/std of observations (clipped at +-10); "
                                    "false = raw observations (a tuning control)."),
}
