"""Reference values for rewardc's differential test: CPython + numpy.

Usage: ref.py CASES.json RESULTS.json

CASES.json: {"cases": [{"id", "source", "fields": [[name, dim, rows, cols,
group, scalar], ...], "n", "obs": {name: [hex floats, component-major: component k of
env e at k*n+e]}, "components": [names], "constants": {name: value},
"quaternion_order": "xyzw" | "wxyz"}]}. Every number travels as float.hex()
text so NaN, inf and every bit survive; a matrix observable (rows > 0) is
row-major per env; an observable with a group is read as group["name"];
constants are numbers, booleans, lists (vectors), lists of lists (matrices)
or objects (dicts), passed to the reward by name. The Isaac Gym quaternion
helpers (isaacgym_helpers.py) are visible to every reward.

Numpy-style rewards run once per env with observables as 1-D float64 arrays;
torch-style ones (torch. calls, x[:, k]) run once on (n, d) arrays through the
stand-in torch module beside this file. Components come from the returned
dict when the reward returns (total, dict); otherwise each component name (a
variable or the source text of a term) is evaluated in the reward's locals as
they are at its return.

RESULTS.json: {"results": [{"id", "style", "from_dict", "error",
"totals": [hex], "components": {name: [hex] or null}}]}; error is set (and
the values absent) when Python raised; a component is null when it cannot be
traced (see assigned_once).

tanh: rewardc computes it with its own vectorisable formula
(runtime::ops::Tanh, within 2 ulp of the exact value; glibc documents 2 ulp
for its own), so the two may differ by up to TANH_ULPS ulp, which an
operation after it (a comparison, %, floor, a large factor after a
cancellation) can make visible. A case whose source calls tanh is therefore
run twice more, with every tanh result moved TANH_ULPS ulp down and up (kept
within [-1, 1]), and its result carries "low" and "high": {"totals",
"components"} of those runs. The test accepts a value that equals the plain
result, or either of these, or lies between them.
"""
import json
import math
import os
import re
import sys
import textwrap
import types
import typing

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import numpy as np  # noqa: E402
import torch  # noqa: E402  (the stand-in)
import isaacgym_helpers  # noqa: E402

np.seterr(all="ignore")
TANH_ULPS = 4  # rewardc's bound (2 ulp) plus glibc's (2 ulp)
_numpy_tanh = np.tanh
_math_tanh = math.tanh


def shifted_tanh(direction):
    """numpy's tanh with each result moved TANH_ULPS doubles towards direction (+-inf)."""

    def tanh(x, *args, **kwargs):
        y = _numpy_tanh(x, *args, **kwargs)
        for _ in range(TANH_ULPS):
            y = np.nextafter(y, direction)
        return np.clip(y, -1.0, 1.0)

    return tanh


def use_tanh(np_tanh):
    """Every spelling of tanh a reward may call (np.tanh, math.tanh, torch.tanh) becomes np_tanh."""
    np.tanh = np_tanh
    math.tanh = _math_tanh if np_tanh is _numpy_tanh else (lambda x: float(np_tanh(float(x))))


# `from isaacgym.torch_utils import quat_mul` (and IsaacGymEnvs' spellings) finds the helpers
for _name in ("isaacgym", "isaacgym.torch_utils", "isaacgymenvs", "isaacgymenvs.utils",
              "isaacgymenvs.utils.torch_jit_utils", "utils", "utils.torch_jit_utils"):
    _module = types.ModuleType(_name)
    _module.__dict__.update(isaacgym_helpers.EXPORTS)
    sys.modules[_name] = _module
TORCH_STYLE = re.compile(r"\btorch\.|\[\s*:\s*,|\[\s*\.\.\.\s*,")
ENTRY_NAMES = ("reward_function", "compute_reward", "reward")


def entry_function(namespace, source):
    for name in ENTRY_NAMES:
        if callable(namespace.get(name)):
            return namespace[name]
    defs = re.findall(r"^def\s+(\w+)", source, re.M)
    return namespace[defs[-1]]


class ReturnLocals:
    """Captures the locals of one function's frame at its return."""

    def __init__(self, code):
        self.code = code
        self.locals = None

    def __call__(self, frame, event, arg):
        if event == "call" and frame.f_code is self.code:
            return self.local
        return None

    def local(self, frame, event, arg):
        if event == "return":
            self.locals = dict(frame.f_locals)
        return self.local


def call(fn, kwargs, want_locals):
    if not want_locals:
        return fn(**kwargs), None
    tracer = ReturnLocals(fn.__code__)
    sys.settrace(tracer)
    try:
        result = fn(**kwargs)
    finally:
        sys.settrace(None)
    return result, tracer.locals


def split(result):
    if isinstance(result, tuple) and len(result) == 2 and isinstance(result[1], dict):
        return result[0], result[1]
    if isinstance(result, tuple) and len(result) == 2:
        return result[0], None  # (reward, reset): the termination flag is not the reward's
    return result, None


def constant_value(v, torch_style):
    if isinstance(v, bool) or isinstance(v, (int, float)):
        return v
    if isinstance(v, dict):
        return dict(v)
    # a list of whole numbers is an index list (an int64 tensor in Isaac Gym's code)
    whole = all(isinstance(x, int) and not isinstance(x, bool) for x in v)
    a = np.array(v, dtype=np.int64 if whole else np.float64)
    return torch.as_tensor(a) if torch_style else a


def assigned_once(source, text):
    """True when every name in a component's text is bound at most once.

    A term seen through a variable keeps the value its names had at that
    definition; evaluating it at the return is right only when none of them
    is rebound later, so other traced components are not compared."""
    for name in set(re.findall(r"\b[A-Za-z_]\w*\b", text)):
        binds = re.findall(rf"^\s*(?:for\s+)?[\w\s,]*\b{name}\b[\w\s,]*(?:=(?!=)|[-+*/]=|\s+in\b)", source, re.M)
        if len(binds) > 1:
            return False
    return True


def run_case(case):
    # a file indented as a whole is read from its margin, as rewardc reads it
    source = textwrap.dedent(case["source"])
    n = case["n"]
    fields = case["fields"]
    obs = {f[0]: np.array([float.fromhex(v) for v in case["obs"][f[0]]]).reshape(f[1], n) for f in fields}
    shapes = {f[0]: (f[2], f[3]) if len(f) > 3 and f[2] > 0 else None for f in fields}
    groups = {f[0]: f[4] for f in fields if len(f) > 4 and f[4]}
    scalars = {f[0] for f in fields if len(f) > 5 and f[5]}
    torch_style = bool(TORCH_STYLE.search(source))
    isaacgym_helpers.ORDER = case.get("quaternion_order", "wxyz")
    constants = {k: constant_value(v, torch_style) for k, v in case.get("constants", {}).items()}
    namespace = {"np": np, "numpy": np, "torch": torch, "math": math, "__name__": "reward_module"}
    # annotations are evaluated when a def runs; LLM output uses these without importing them
    namespace.update({"Tuple": typing.Tuple, "Dict": typing.Dict, "List": typing.List})
    namespace.update(isaacgym_helpers.EXPORTS)
    namespace.update(constants)
    exec(compile(source, case["id"], "exec"), namespace)
    fn = entry_function(namespace, source)
    params = fn.__code__.co_varnames[: fn.__code__.co_argcount]
    fields = [(f[0], f[1]) for f in fields if f[0] not in groups]

    def batched(name):
        # a scalar observable is a (n,) tensor in torch code, a vector one (n, d)
        a = obs[name][0] if name in scalars else obs[name].T
        if shapes[name]:
            a = a.reshape((n,) + tuple(shapes[name]))
        return torch.as_tensor(a)

    def one_env(name, e):
        a = obs[name][:, e].copy()
        return a.reshape(shapes[name]) if shapes[name] else a

    def group_values(value_of):
        out = {}
        for name, group in groups.items():
            out.setdefault(group, {})[name] = value_of(name)
        return out
    names = case["components"]
    totals = np.empty(n)
    comps = {c: np.empty(n) for c in names}
    from_dict = False

    def components_of(d, local, globals_):
        if d is not None:
            return [d[c] for c in names]
        return [eval(c, globals_, local) for c in names]

    # observables read without being parameters (W0103) are globals of the reward
    if torch_style:
        namespace.update({name: batched(name) for name, _ in fields if name not in namespace})
        given = {name: batched(name) for name, _ in fields}
        given.update(group_values(batched))
        given.update(constants)
        kwargs = {p: given[p] for p in params if p in given}
        result, local = call(fn, kwargs, bool(names))
        total, d = split(result)
        from_dict = d is not None
        totals[:] = np.broadcast_to(np.asarray(total, dtype=np.float64), (n,))
        if names:
            for c, v in zip(names, components_of(d, local, namespace)):
                comps[c][:] = np.broadcast_to(np.asarray(v, dtype=np.float64), (n,))
    else:
        free = {name for name, _ in fields if name not in namespace}
        for e in range(n):
            for name, _ in fields:
                if name in free:
                    namespace[name] = one_env(name, e)
            given = {name: one_env(name, e) for name, _ in fields}
            given.update(group_values(lambda name: one_env(name, e)))
            given.update(constants)
            kwargs = {p: given[p] for p in params if p in given}
            result, local = call(fn, kwargs, bool(names))
            total, d = split(result)
            from_dict = d is not None
            totals[e] = float(total)
            if names:
                for c, v in zip(names, components_of(d, local, namespace)):
                    comps[c][e] = float(v)
    return {
        "style": "torch" if torch_style else "numpy",
        "from_dict": from_dict,
        "totals": [float(v).hex() for v in totals],
        "components": {
            c: [float(v).hex() for v in comps[c]] if from_dict or assigned_once(source, c) else None for c in names
        },
    }


def main():
    with open(sys.argv[1]) as f:
        cases = json.load(f)["cases"]
    results = []
    for case in cases:
        try:
            r = run_case(case)
            if "tanh" in case["source"]:
                for key, direction in (("low", -np.inf), ("high", np.inf)):
                    use_tanh(shifted_tanh(direction))
                    try:
                        bound = run_case(case)
                    except Exception:  # nothing to widen with: the plain result stands
                        bound = None
                    finally:
                        use_tanh(_numpy_tanh)
                    if bound is not None:
                        r[key] = {"totals": bound["totals"], "components": bound["components"]}
        except Exception as ex:  # a Python exception skips the case (counted by the test)
            r = {"error": f"{type(ex).__name__}: {ex}"}
        r["id"] = case["id"]
        results.append(r)
    with open(sys.argv[2], "w") as f:
        json.dump({"results": results}, f)


if __name__ == "__main__":
    main()
