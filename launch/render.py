"""Write a video of one deterministic episode of a run's policy, headless.

  MUJOCO_GL=egl python launch/render.py --run_dir=runs/walker-walk/rlff-alpha15/seed0
  MUJOCO_GL=osmesa python launch/render.py --run_dir=RUN --out=walker.gif --checkpoint=latest

The policy acts with its mean action on the dense reward, from the start state given by --seed.
MUJOCO_GL defaults to egl; osmesa (apt install libosmesa6) renders on any CPU.
"""

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # Before anything imports MuJoCo.

# The imports below come after MUJOCO_GL is set (E402), the first for its side effect (F401).
import _bootstrap  # noqa: F401,E402  (puts the checkout on sys.path first)

from absl import flags  # noqa: E402  (after MUJOCO_GL)

from rlff.analysis import video  # noqa: E402  (after MUJOCO_GL)
from rlff.training import cli, rundirs  # noqa: E402

_RUN_DIR = flags.DEFINE_string("run_dir", None, "Run directory.", required=True)
_CHECKPOINT = flags.DEFINE_string("checkpoint", "best",
                                  "best (highest evaluation; latest if none), latest, or a path.")
_OUT = flags.DEFINE_string("out", None, "Output .mp4 or .gif (default <run_dir>/video.mp4).")
_SEED = flags.DEFINE_integer("seed", 0, "Seeds the episode's start state.", lower_bound=0)
_WIDTH = flags.DEFINE_integer("width", 320, "Frame width.", lower_bound=16)
_HEIGHT = flags.DEFINE_integer("height", 240, "Frame height.", lower_bound=16)
_CAMERA = flags.DEFINE_integer("camera", 0, "Camera id of the task's model.", lower_bound=0)
_FPS = flags.DEFINE_integer("fps", 30, "Frames per second of the video.", lower_bound=1)
_MAX_STEPS = flags.DEFINE_integer("max_steps", None, "Stop the episode early.", lower_bound=1)
_FORCE = flags.DEFINE_bool("force", False, "Replace --out if it exists.")


def main(argv):
  if len(argv) > 1:
    cli.fail(f"unexpected arguments: {' '.join(argv[1:])}")
  video.check_backend()
  out = cli.output_path(_OUT.value or f"{_RUN_DIR.value}/video.mp4", _FORCE.value, video.FORMATS)
  agent, config, info = rundirs.load_agent(_RUN_DIR.value, _CHECKPOINT.value)
  frames, total = video.episode_frames(agent, config.task, _SEED.value, _WIDTH.value,
                                       _HEIGHT.value, _CAMERA.value, _MAX_STEPS.value)
  video.write(frames, out, _FPS.value)
  print(f"wrote {out}: {len(frames)} frames, dense return {total:.1f} "
        f"({info['checkpoint']}, step {info['step']})")


if __name__ == "__main__":
  cli.run(main)
