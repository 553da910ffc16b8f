"""jitterlab: which motion-smoothing method makes noisy 3D human pose data look right."""

__version__ = "0.1.0"
