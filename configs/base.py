"""Every default of rlff, each documented where it is declared (the methods' own parameters,
`shaping`, are declared with the methods in rlff/methods/registry.py).

Domain files (`configs/walker.py`, ...) start from `get_base_config` and apply the config string.
Each group of fields is one small function (`_ppo`, `_runtime`, ...), read top to bottom.
"""

import ml_collections
from ml_collections import config_dict

from rlff.experiments.config import apply_config_string, validate
from rlff.methods import registry


def get_base_config() -> ml_collections.ConfigDict:
  """Every default, one group a function below, each field documented where it is declared."""
  c = ml_collections.ConfigDict()
  _run(c)
  c.gym = _gym()
  c.demos = _demos()
  c.failures = _failures()
  c.shaping = _shaping()
  c.discriminator = _discriminator()
  c.ppo = _ppo()
  c.network = _network()
  c.runtime = _runtime()
  c.eval = _eval()
  c.checkpoint = _checkpoint()
  return c


def _run(c: ml_collections.ConfigDict) -> None:
  """What to run: the task, the method, the seed, how long, how sparse."""
  c.task = "walker-walk"        # dm_control suite task (`domain-task`) or Gymnasium MuJoCo id
                                # (`Walker2d-v5`; configs/gym/).
  c.method = "rlff"             # The paper's; any name in rlff/methods/registry.py's METHODS
                                # (the README's methods table is made from it).
  c.seed = 0                    # Seeds networks, environments, sampling and minibatch order.
  c.steps = 1_000_000           # Total environment steps (rounded up to whole iterations).
  c.alpha = 1                   # Sparsity: the reward arrives every alpha steps (1 = dense).
  c.sparse_mode = "accumulate"  # accumulate (window sums, sparse return == dense) or sample.


def _gym() -> ml_collections.ConfigDict:
  """Gymnasium's tasks only."""
  g = ml_collections.ConfigDict()
  g.terminate_when_unhealthy = True  # Gymnasium tasks that end when the robot falls (Hopper,
                                     # Walker2d, Humanoid, ...): false = never (a control).
                                     # Training only; evaluation keeps the standard task.
  return g


def _demos() -> ml_collections.ConfigDict:
  """Expert demonstrations (pofd, gail; rlff's failures are derived from them)."""
  g = ml_collections.ConfigDict()
  g.path = ""             # Expert demonstrations (.npz); "" = the set rlff ships for the task.
  return g


def _failures() -> ml_collections.ConfigDict:
  """Failed experiences (rlff)."""
  g = ml_collections.ConfigDict()
  g.path = ""          # Failed experiences (.npz); "" = derive them with `generator`:
  g.generator = "random_actions"  # random_actions (the paper's, from the expert demos)
                                  # or random_policy (as many episodes as the demos).
  g.seed = 0           # Seeds the derived failures.
  g.margin = 0.0       # > 0: keep failure episodes below margin x expert mean return.
  g.own_episodes = False  # True: the run's own failed episodes (fell, or returned below
                          # own_margin x the expert set's mean) replace the set's pairs,
                          # first in first out (rlff/methods/own_failures.py).
  g.own_margin = 0.5      # Where an own episode counts as failed (ignored for falls).
  g.relative = False      # True: failures relative to the run, no reference set: among its
                          # last `window` episodes the worst `worst_share` by return and the
                          # `fall_steps` steps before each fall; D trains on the rest of those
                          # samples against them (rlff/methods/relative_failures.py).
  g.worst_share = 0.2     # q: the share of the window's episodes labelled failed, in (0, 1).
  g.fall_steps = 50       # N: the steps before a fall labelled failed (0 = none).
  g.window = 64           # Recent episodes the labels are drawn from (at least 4).
  g.labels = "worst"      # worst | shuffled (the control: as many episodes and fall tails,
                          # picked at random from the window).
  return g


def _shaping() -> ml_collections.ConfigDict:
  """The methods' own parameters, each declared (default, meaning, choices) once, with the
  methods that read it, in rlff/methods/registry.py (SHAPING, and each Method's `fields`)."""
  return ml_collections.ConfigDict(
      {name: spec[0] for name, spec in registry.SHAPING.items()})


def _discriminator() -> ml_collections.ConfigDict:
  """D(s, a) of rlff, pofd and gail."""
  g = ml_collections.ConfigDict()
  g.hidden = (64, 64)    # MLP on (normalized observation, action), or observation only.
  g.activation = "tanh"  # tanh | relu | elu, between its hidden layers.
  g.learning_rate = 3e-4  # Adam, constant over the run.
  g.epochs = 1           # Passes over each rollout per iteration.
  g.batch_size = 512     # Half from the rollout, half from the reference set.
  g.gradient_penalty = 0.0  # Weight of (||grad f|| - 1)^2 at interpolates.
  g.label_smoothing = 0.0  # eps: targets 1 - eps (policy) and eps (reference), so D cannot
                           # saturate (|logit| <= log((1 - eps) / eps)); in [0, 0.5).
  g.state_only = False     # True: D(s), blind to the action (needed by
                           # shaping.failure_term=potential, whose potential is log D(s)).
  return g


def _ppo() -> ml_collections.ConfigDict:
  """The PPO core every method shares."""
  g = ml_collections.ConfigDict()
  g.num_envs = 32           # Environments stepped in lockstep across all actors.
  g.unroll_length = 128     # Steps per environment per iteration; batch = num_envs x this.
  g.epochs = 10             # Passes over each batch.
  g.num_minibatches = 4     # Minibatches per pass (1024 samples at the defaults).
  g.learning_rate = 1e-3    # Adam, annealed linearly to 0 over the run when anneal_lr.
  g.anneal_lr = True        # Linear decay of the learning rate to 0 at the last iteration.
  g.gamma = 0.99            # Discount.
  g.gae_lambda = 0.95       # GAE lambda.
  g.clip_eps = 0.2          # Surrogate clipping range.
  g.entropy_coef = config_dict.placeholder(float)  # Entropy bonus (the paper's -H(pi) term);
                                                   # unset = the method's own (registry: rlff
                                                   # 0.01, the others 0).
  g.value_coef = 0.5        # Weight of the value loss.
  g.max_grad_norm = 0.5     # Global gradient-norm clip.
  g.scale_rewards = True    # Divide the env reward by the running std of the return.
  g.scale_after_shaping = False  # Scale r' instead: the method's terms then meet the env
                                 # reward in its own units, as in the paper's Eq. 4.
  return g


def _network() -> ml_collections.ConfigDict:
  """The policy and value networks."""
  g = ml_collections.ConfigDict()
  g.policy_hidden = (64, 64)   # Policy mean MLP.
  g.value_hidden = (64, 64)    # Separate value MLP.
  g.activation = "tanh"       # tanh | relu | elu, in both MLPs.
  g.init_log_std = -0.5        # Log std at the start (sigma 0.61).
  g.state_dependent_std = False  # True: log std = init + a second head of the policy MLP
                                 # (bounded); false: one parameter per action dimension.
  g.normalize_observations = True  # Running mean/std of observations (clipped at +-10);
                                   # false = raw observations (a tuning control).
  return g


def _runtime() -> ml_collections.ConfigDict:
  """Where actors live and how a run uses the machine's cores."""
  g = ml_collections.ConfigDict()
  g.layout = "auto"       # auto: kind, num_actors, learner_threads, compiled_update left unset
                          # are chosen at start for this machine by a measured rule
                          # (rlff/experiments/layout.py), logged and recorded in config.json;
                          # fixed: the defaults before auto (processes, 2 actors at most, one
                          # learner thread). A resumed run keeps what it recorded.
  g.kind = config_dict.placeholder(str)          # inprocess | processes | ray (auto: processes
                                                 # with 2+ cores, else inprocess).
  g.num_actors = config_dict.placeholder(int)    # Actors; envs split between them (auto: one
                                                 # per core, one core left with policy_lag=1).
  g.learner_threads = config_dict.placeholder(int)  # Torch's and numpy's BLAS threads for the
                          # learner (auto: one; more spin at every barrier, and with another
                          # process on a core the update is 60x slower: layout.py).
  g.compiled_update = config_dict.placeholder(bool)  # PPO's minibatch step compiled into one
                          # graph (rlff/agent/compiled_step.py): the same math, last bits
                          # differ from eager and between processors; needs a C++ compiler
                          # (auto: layout.py's rule).
  g.max_restarts = 3      # Dead actors restarted per run (processes, ray); then stop.
  g.actor_timeout_s = 0.0  # An actor with no answer this long is hung: ended (SIGKILL,
                           # ray.kill) and restarted as a dead one is. 0 = measured:
                           # 10x the longest answer so far, at least 60 s
                           # (rlff.runtime.base.Patience).
  g.policy_lag = 0        # 1: the actors collect the next rollout with the parameters
                          # before each update while the learner updates (an
                          # asynchronous learner: both cores busy; PPO's ratio is then
                          # taken against a policy one update old). Changes what is
                          # learned; the same samples on every runtime. Actors and
                          # learner then run at once: on two cores num_actors=1 leaves
                          # the learner a core (docs/performance.md).
  g.address = ""          # ray: cluster to join ("auto", "ray://host:10001");
                          # "" starts a local Ray instance.
  return g


def _eval() -> ml_collections.ConfigDict:
  """Deterministic evaluation on the dense reward."""
  g = ml_collections.ConfigDict()
  g.every_steps = 50_000   # Deterministic evaluation on the dense reward (0 = end only),
                           # on the actors between iterations, episodes split among them,
                           # this far apart over the last final_evaluations evaluations.
  g.early_every_steps = 100_000  # Apart before that stretch (0 = every_steps throughout):
                                 # the curve's shape needs fewer, and each costs ~10k steps.
  g.episodes = 10          # Episodes per evaluation, one per fixed evaluation seed.
  g.final_evaluations = 5  # A run's final return: the mean of its last this many
                           # evaluations (one 10-episode evaluation swings by +-150).
  g.task = ""              # Evaluate on this task instead ("" = the training task): a dense
                           # twin judged on its sparse task (train cartpole-swingup, judge
                           # cartpole-swingup_sparse). Same observation and action sizes.
  return g


def _checkpoint() -> ml_collections.ConfigDict:
  """Checkpoints (atomic, checksummed)."""
  g = ml_collections.ConfigDict()
  g.every_steps = 100_000  # Also written at the end and on Ctrl-C / SIGTERM.
  g.keep = 2               # Newest checkpoints kept on disk.
  return g


def make_config(domain: str, default_task: str, arg: str | None) -> ml_collections.ConfigDict:
  config = get_base_config()
  config.task = f"{domain}-{default_task}"
  apply_config_string(config, domain, arg)
  return validate(config)


def make_gym_config(task: str, arg: str | None) -> ml_collections.ConfigDict:
  """A Gymnasium MuJoCo task's config: the same defaults, the same config string."""
  config = get_base_config()
  config.task = task
  apply_config_string(config, task.rsplit("-v", 1)[0], arg)
  return validate(config)


def get_config(arg=None):
  """Any suite task from the config string, e.g. `configs/base.py:task=cartpole-balance`."""
  return make_config("walker", "walk", arg)
