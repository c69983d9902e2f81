"""The package version (one place; the build and ``agv-mj --version`` read it)."""

__version__ = "0.2.0"
