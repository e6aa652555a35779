"""The package version: the installed distribution's, or the source tree's own."""

from importlib import metadata

SOURCE_VERSION = "0.1.0"
"""The version of this source tree (pyproject.toml's), used when it is not installed."""

try:
    __version__ = metadata.version("rrr_pin")
except metadata.PackageNotFoundError:  # a source tree on PYTHONPATH
    __version__ = SOURCE_VERSION
