"""Spaces for rewardc.VecEnv: gymnasium's Box when gymnasium imports, else a
small Box with the same attributes (shape, low, high, dtype) and methods
(sample, contains, seed).

gymnasium is looked for once, here; REWARDC_GYMNASIUM=0 in the environment
makes rewardc act as if it were absent.
"""

import os

import numpy as np

gymnasium = None
if os.environ.get("REWARDC_GYMNASIUM", "1") != "0":
    try:
        import gymnasium
    except ImportError:
        gymnasium = None


class _Box:
    """A box in R^shape: low <= x <= high elementwise (bounds may be infinite)."""

    def __init__(self, low, high, shape=None, dtype=np.float32, seed=None):
        self.dtype = np.dtype(dtype)
        if shape is None:
            shape = np.broadcast(np.asarray(low), np.asarray(high)).shape
        self.shape = tuple(int(s) for s in shape)
        self.low = np.broadcast_to(np.asarray(low, dtype=self.dtype), self.shape).copy()
        self.high = np.broadcast_to(np.asarray(high, dtype=self.dtype), self.shape).copy()
        if np.any(self.low > self.high):
            raise ValueError("Box: low must not exceed high")
        self._np_random = None
        if seed is not None:
            self.seed(seed)

    @property
    def np_random(self):
        if self._np_random is None:
            self._np_random = np.random.default_rng()
        return self._np_random

    def seed(self, seed=None):
        self._np_random = np.random.default_rng(seed)
        return [seed]

    def is_bounded(self, manner="both"):
        below = bool(np.all(np.isfinite(self.low)))
        above = bool(np.all(np.isfinite(self.high)))
        if manner == "both":
            return below and above
        if manner == "below":
            return below
        if manner == "above":
            return above
        raise ValueError("manner must be 'both', 'below' or 'above'")

    def sample(self):
        """Uniform where both bounds are finite, else normal (shifted past a finite bound)."""
        rng = self.np_random
        low, high = self.low.astype(np.float64), self.high.astype(np.float64)
        out = rng.normal(size=self.shape)
        lo_only = np.isfinite(low) & ~np.isfinite(high)
        hi_only = ~np.isfinite(low) & np.isfinite(high)
        both = np.isfinite(low) & np.isfinite(high)
        out[lo_only] = low[lo_only] + rng.exponential(size=self.shape)[lo_only]
        out[hi_only] = high[hi_only] - rng.exponential(size=self.shape)[hi_only]
        out[both] = rng.uniform(low[both], high[both])
        return out.astype(self.dtype)

    def contains(self, x):
        x = np.asarray(x)
        return bool(
            x.shape == self.shape
            and np.can_cast(x.dtype, self.dtype)
            and np.all(x >= self.low)
            and np.all(x <= self.high)
        )

    __contains__ = contains

    def __eq__(self, other):
        return (
            isinstance(other, _Box)
            and self.shape == other.shape
            and self.dtype == other.dtype
            and np.array_equal(self.low, other.low)
            and np.array_equal(self.high, other.high)
        )

    def __repr__(self):
        lo = self.low.min() if self.low.size else 0
        hi = self.high.max() if self.high.size else 0
        return f"Box({lo}, {hi}, {self.shape}, {self.dtype})"


Box = gymnasium.spaces.Box if gymnasium is not None else _Box
