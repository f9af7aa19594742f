"""Train one run.

  python launch/run.py --config=configs/walker.py:alpha=15 --config.ppo.learning_rate=1e-4
  python launch/run.py --config=configs/walker.py:alpha=15 --resume   # continue where it stopped
  python launch/run.py --config=configs/walker.py:alpha=15 --restart  # start over (old run kept)
"""

import _bootstrap  # noqa: F401  (puts the checkout on sys.path first)

from absl import flags, logging

from rlff.training import cli
from rlff.training.config import validate
from rlff.training import rundirs
from rlff.training.rundirs import default_run_dir
from rlff.training.train import train

_CONFIG = cli.define_config("config", str(_bootstrap.ROOT / "configs/walker.py"),
                            "Run config: path[:key=value,...].")
_RUN_DIR = flags.DEFINE_string("run_dir", None,
                               "Run directory (default runs/<task>/<method>-alpha<a>/seed<k>).")
_RESUME = flags.DEFINE_bool("resume", False,
                            "Continue the run in --run_dir from its latest checkpoint.")
_RESTART = flags.DEFINE_bool("restart", False, "Start over in --run_dir on purpose: an existing "
                             "run directory is first moved aside (renamed *.moved-<time>).")
_TENSORBOARD = flags.DEFINE_bool("tensorboard", True, "Write TensorBoard events.")


def main(argv):
  if len(argv) > 1:
    cli.fail(f"unexpected arguments: {' '.join(argv[1:])}")
  config = validate(cli.config_value(_CONFIG))
  run_dir = _RUN_DIR.value or default_run_dir(config)
  result = train(config, run_dir, resume=_RESUME.value, tensorboard=_TENSORBOARD.value,
                 restart=_RESTART.value)
  if result["stopped"]:
    logging.info("stopped at step %d; continue with --resume --run_dir=%s", result["step"], run_dir)
  else:
    final = rundirs.final_return(run_dir, config.eval.final_evaluations)
    logging.info("done: %s at step %d, last eval return %s, final return (mean of the last %d "
                 "evaluations) %s", run_dir, result["step"], result["eval_return"],
                 config.eval.final_evaluations, "-" if final is None else f"{final:.1f}")


if __name__ == "__main__":
  cli.run(main)
