"""Reference values for rewardc's differential test: CPython + numpy.

Usage: ref.py CASES.json RESULTS.json

CASES.json: {"cases": [{"id", "source", "fields": [[name, dim], ...], "n",
"obs": {name: [hex floats, component-major: component k of env e at k*n+e]},
"components": [names]}]}. Every number travels as float.hex() text so NaN,
inf and every bit survive.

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
"""
import json
import math
import os
import re
import sys
import textwrap

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import numpy as np  # noqa: E402
import torch  # noqa: E402  (the stand-in)

np.seterr(all="ignore")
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
    return result, None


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
    obs = {name: np.array([float.fromhex(v) for v in case["obs"][name]]).reshape(dim, n) for name, dim in fields}
    torch_style = bool(TORCH_STYLE.search(source))
    namespace = {"np": np, "numpy": np, "torch": torch, "math": math, "__name__": "reward_module"}
    exec(compile(source, case["id"], "exec"), namespace)
    fn = entry_function(namespace, source)
    params = fn.__code__.co_varnames[: fn.__code__.co_argcount]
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
        namespace.update({name: torch.as_tensor(obs[name].T) for name, _ in fields if name not in namespace})
        kwargs = {p: torch.as_tensor(obs[p].T) for p in params if p in obs}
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
                    namespace[name] = obs[name][:, e].copy()
            kwargs = {p: obs[p][:, e].copy() for p in params if p in obs}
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
        except Exception as ex:  # a Python exception skips the case (counted by the test)
            r = {"error": f"{type(ex).__name__}: {ex}"}
        r["id"] = case["id"]
        results.append(r)
    with open(sys.argv[2], "w") as f:
        json.dump({"results": results}, f)


if __name__ == "__main__":
    main()
