"""roadevo: evolved CTRNN road followers that choose how they see colour.

A re-implementation of "Evolving robust road following with dynamic colour
perception" (ECAL 2013) as research software. See ``docs/architecture.md``.
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("roadevo")
except PackageNotFoundError:  # running from a source tree without install
    __version__ = "0.0.0+unknown"

__all__ = ["__version__"]

from roadevo.envs import register_envs as _register_envs

_register_envs()  # gymnasium.make("roadevo/RoadFollowing-v0") works after `import roadevo`

