"""Videos of a policy: one deterministic dense-reward episode, rendered headless by MuJoCo.

Rendering needs an OpenGL backend chosen before MuJoCo is imported: MUJOCO_GL=egl (GPU or
Mesa's EGL) or MUJOCO_GL=osmesa (Debian's libosmesa6, software). GIFs are written with Pillow;
MP4 needs imageio with its ffmpeg plugin (`pip install -e .[render]`).
"""

import importlib
import pathlib

import numpy as np

from rlff.errors import UserError

FORMATS = (".gif", ".mp4")
_HINT = "set MUJOCO_GL=egl or MUJOCO_GL=osmesa (apt install libosmesa6)"


def check_backend() -> None:
  """Fails with one line if MUJOCO_GL names a backend this machine cannot load. dm_control
  loads it on import, so this must run before anything imports dm_control."""
  import os
  backend = os.environ.get("MUJOCO_GL", "")
  try:
    importlib.import_module("dm_control._render")
  except Exception as e:  # noqa: BLE001  (each GL backend fails in its own way)
    raise UserError(f"cannot load the MUJOCO_GL={backend} rendering backend "
                    f"({type(e).__name__}); {_HINT}") from None


def episode_frames(agent, task: str, seed: int, width: int = 320, height: int = 240,
                   camera: int = 0, max_steps: int | None = None):
  """(frames [T, H, W, 3] uint8, dense return) of one episode acting with the policy mean."""
  from rlff.agent.episodes import policy_mean, run_episodes
  from rlff.envs import make_environment
  env = make_environment(task, seed, alpha=1)
  render = lambda: env.render(height, width, camera)
  env.reset()
  try:
    frames = [render()]  # The start state; run_episodes resets to the same one.
  except Exception as e:  # noqa: BLE001  (each GL backend fails in its own way)
    raise UserError(f"cannot render ({type(e).__name__}); {_HINT}") from None
  env.reseed(seed)
  returns = run_episodes([env], policy_mean(agent), max_steps=max_steps,
                         on_step=lambda *unused: frames.append(render()))
  env.close()
  return np.stack(frames), float(returns[0])


def write(frames: np.ndarray, path, fps: int = 30) -> pathlib.Path:
  """Writes frames as a GIF or an MP4 (by the suffix), atomically."""
  path = pathlib.Path(path)
  suffix = path.suffix.lower()
  if suffix not in FORMATS:
    raise UserError(f"{path}: the video must be a {' or '.join(FORMATS)} file")
  tmp = path.with_name(f".{path.name}.tmp{suffix}")
  path.parent.mkdir(parents=True, exist_ok=True)
  if suffix == ".gif":
    from PIL import Image
    images = [Image.fromarray(f) for f in frames]
    images[0].save(tmp, save_all=True, append_images=images[1:], duration=round(1000 / fps),
                   loop=0)
  else:
    try:
      import imageio.v2 as imageio
      imageio.mimwrite(tmp, list(frames), fps=fps, codec="libx264", macro_block_size=8)
    except ImportError:
      raise UserError("MP4 needs imageio and imageio-ffmpeg (pip install -e .[render]); "
                      "or write a .gif") from None
  tmp.replace(path)
  return path
