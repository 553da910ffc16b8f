"""jitterlab: which motion-smoothing method makes noisy 3D human pose data look right."""

from importlib import metadata

try:
    __version__ = metadata.version("jitterlab")
except metadata.PackageNotFoundError:  # run from a checkout that was never installed
    __version__ = "0+unknown"
