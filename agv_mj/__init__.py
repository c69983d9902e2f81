"""agv-mj: the analytic AGV dynamics of a 1996 thesis, and the same vehicle in MuJoCo.

Importing the package has no side effects; submodules are imported on use::

    from agv_mj.spec import load_spec
    spec = load_spec("models/concic3.toml")
"""

from agv_mj.version import __version__

__all__ = ["__version__"]
