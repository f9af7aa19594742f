"""How the process runtime starts its workers: forked from multiprocessing's forkserver, a
server that has imported what builds the actors (torch, the simulators) once. A worker, or its
replacement after a death, then starts without seconds of imports, and never inherits the
learner's threads as a plain fork would. Where the platform has no forkserver (Windows), or its
server cannot start (a TMPDIR too long for its AF_UNIX socket), each worker is a fresh
interpreter instead.
"""

import functools
import multiprocessing as mp


def modules_of(recipe) -> set[str]:
  """The modules a recipe's callables live in, through nested functools.partial objects."""
  if isinstance(recipe, functools.partial):
    parts = (recipe.func, *recipe.args, *recipe.keywords.values())
    return set().union(*map(modules_of, parts))
  module = getattr(recipe, "__module__", None) if callable(recipe) else None
  return {module} if module else set()


def fresh_interpreters():
  return mp.get_context("spawn")


def context(recipes, *modules: str):
  """The forkserver, preloaded with `modules` and those the recipes' callables live in."""
  if "forkserver" not in mp.get_all_start_methods():
    return fresh_interpreters()
  server = mp.get_context("forkserver")
  # Read only when the server starts, with the first run of this process.
  server.set_forkserver_preload(sorted(set(modules).union(*map(modules_of, recipes))))
  return server
