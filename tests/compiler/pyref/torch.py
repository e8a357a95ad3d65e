"""A numpy-backed stand-in for the few torch calls reward functions make.

The differential test (tests/compiler/differential_test.cc) runs torch-style
rewards with this module on sys.path: observables are (N, d) float64 Tensors,
which are plain ndarrays with torch's method spellings added. `dim` maps to
numpy's `axis`; reductions return values only (as rewardc reads them, not
torch's (values, indices) pairs).
"""
import numpy as np

float32 = np.float32
float64 = np.float64
bool = np.bool_  # noqa: A001 (torch.bool)


class Tensor(np.ndarray):
    """An ndarray answering to torch's method names."""

    def abs(self):
        return np.abs(self)

    def sum(self, dim=None, keepdim=False, axis=None, **kw):
        return _reduce(np.sum, self, dim if dim is not None else axis, keepdim)

    def mean(self, dim=None, keepdim=False, axis=None, **kw):
        return _reduce(np.mean, self, dim if dim is not None else axis, keepdim)

    def max(self, dim=None, keepdim=False, axis=None, **kw):
        return _reduce(np.max, self, dim if dim is not None else axis, keepdim)

    def min(self, dim=None, keepdim=False, axis=None, **kw):
        return _reduce(np.min, self, dim if dim is not None else axis, keepdim)

    def norm(self, p=2, dim=None, keepdim=False):
        return norm(self, p, dim, keepdim)

    def clamp(self, min=None, max=None):  # noqa: A002 (torch's names)
        return clamp(self, min, max)

    clip = clamp

    def pow(self, y):
        return np.power(self, y)

    def sqrt(self):
        return np.sqrt(self)

    def exp(self):
        return np.exp(self)

    def square(self):
        return np.square(self)

    def tanh(self):
        return np.tanh(self)

    def float(self):
        return self

    double = float

    def bool(self):
        return np.asarray(self).astype(np.bool_).view(Tensor)

    # torch's shape and autograd methods that reward code calls on per-env values
    def unsqueeze(self, dim):
        return np.expand_dims(np.asarray(self), dim).view(Tensor)

    def squeeze(self, dim=None):
        x = np.asarray(self)
        if dim is None:
            return np.squeeze(x).view(Tensor)
        return (np.squeeze(x, axis=dim) if x.shape[dim] == 1 else x).view(Tensor)

    def detach(self):
        return self

    def clone(self):
        return np.array(self).view(Tensor)

    @property
    def device(self):
        return "cpu"


def as_tensor(x):
    a = np.asarray(x)
    # integer tensors (index lists) stay integer, as torch's long tensors do
    return (a if a.dtype.kind in "iu" else a.astype(np.float64)).view(Tensor)


def _wrap(x):
    return x.view(Tensor) if isinstance(x, np.ndarray) else x


def _reduce(f, x, dim, keepdim):
    return _wrap(f(np.asarray(x), axis=dim, keepdims=keepdim))


def tensor(x, dtype=None, device=None):
    return as_tensor(x)


def norm(x, p=2, dim=None, keepdim=False):
    x = np.asarray(x)
    if dim is None:
        x, dim = x.reshape(-1), 0
    return _wrap(np.linalg.norm(x, ord=p, axis=dim, keepdims=keepdim))


def where(cond, a, b):
    return _wrap(np.where(cond, a, b))


def clamp(x, min=None, max=None):  # noqa: A002
    y = np.asarray(x)
    if min is not None:
        y = np.maximum(y, min)
    if max is not None:
        y = np.minimum(y, max)
    return _wrap(y)


clip = clamp


def ones_like(x, dtype=None, device=None):
    return _wrap(np.ones_like(np.asarray(x), dtype=np.float64))


def zeros_like(x, dtype=None, device=None):
    return _wrap(np.zeros_like(np.asarray(x), dtype=np.float64))


def sum(x, dim=None, keepdim=False, dtype=None):  # noqa: A001
    return _reduce(np.sum, x, dim, keepdim)


def mean(x, dim=None, keepdim=False, dtype=None):
    return _reduce(np.mean, x, dim, keepdim)


def max(x, dim=None, keepdim=False):  # noqa: A001
    if isinstance(dim, np.ndarray):  # torch.max(a, b): elementwise
        return _wrap(np.maximum(x, dim))
    return _reduce(np.max, x, dim, keepdim)


def min(x, dim=None, keepdim=False):  # noqa: A001
    if isinstance(dim, np.ndarray):
        return _wrap(np.minimum(x, dim))
    return _reduce(np.min, x, dim, keepdim)


def stack(tensors, dim=0):
    return _wrap(np.stack([np.asarray(t, dtype=np.float64) for t in tensors], axis=dim))


def cat(tensors, dim=0):
    return _wrap(np.concatenate([np.asarray(t, dtype=np.float64) for t in tensors], axis=dim))


concat = cat


def any(x, dim=None, keepdim=False):  # noqa: A001
    return _reduce(np.any, x, dim, keepdim)


def all(x, dim=None, keepdim=False):  # noqa: A001
    return _reduce(np.all, x, dim, keepdim)


def unsqueeze(x, dim):
    return as_tensor(x).unsqueeze(dim)


def squeeze(x, dim=None):
    return as_tensor(x).squeeze(dim)


# torch's names for numpy's arc functions (numpy 1.x has only the arc* spellings)
asin = lambda x: _wrap(np.arcsin(x))  # noqa: E731
acos = lambda x: _wrap(np.arccos(x))  # noqa: E731
atan = lambda x: _wrap(np.arctan(x))  # noqa: E731
atan2 = lambda y, x: _wrap(np.arctan2(y, x))  # noqa: E731


def logical_and(a, b):
    return _wrap(np.logical_and(a, b))


def logical_or(a, b):
    return _wrap(np.logical_or(a, b))


def pow(x, y):  # noqa: A001
    return _wrap(np.power(x, y))


class jit:  # noqa: N801 (torch.jit)
    """@torch.jit.script compiles the function as written: here, the function itself."""

    @staticmethod
    def script(f):
        return f


def cross(a, b, dim=None):
    # torch.cross(a, b, dim=-1) of (N, 3) tensors
    return _wrap(np.cross(a, b, axis=-1 if dim is None else dim))


def __getattr__(name):
    # every other elementwise function (tanh, exp, sqrt, square, abs, ...) is numpy's
    f = getattr(np, name)
    return (lambda *a, **k: _wrap(f(*a, **k))) if callable(f) else f
