"""What the Python module's tests share: where the CLI, the sources and the
paper corpus are, and how to ask the CLI for its answer.

ctest sets PYTHONPATH to build/python, REWARDC_BIN to build/rewardc,
REWARDC_ROLLOUT_HELPER and REWARDC_SOURCE_DIR (tests/python/CMakeLists.txt).
"""

import json
import os
import pathlib
import re
import subprocess

import numpy as np
import pytest

SOURCE_DIR = pathlib.Path(os.environ.get("REWARDC_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2]))
GOLDEN_DIR = SOURCE_DIR / "tests" / "golden"
DEFAULT_GOLDEN_TASK = "quadcopter/hovering"  # as tests/compiler/golden_test.cc


def rewardc_bin():
    path = os.environ.get("REWARDC_BIN")
    if not path:
        pytest.skip("REWARDC_BIN is not set (run through ctest)")
    return path


def shared_dir():
    """../shared beside the source tree (REWARDC_SHARED_DIR overrides); None when absent."""
    env = os.environ.get("REWARDC_SHARED_DIR")
    if env:
        return pathlib.Path(env)
    p = SOURCE_DIR.parent / "shared"
    return p if (p / "corpus").exists() else None


def corpus_rows():
    """(file path, task id) for every reward of the paper corpus; [] when it is absent."""
    shared = shared_dir()
    if shared is None:
        return []
    index = shared / "corpus" / "paper" / "INDEX.tsv"
    rows = []
    for line in index.read_text().splitlines()[1:]:
        fields = line.split("\t")
        if len(fields) >= 2 and fields[0]:
            rows.append((shared / "corpus" / "paper" / fields[0], fields[1]))
    return rows


def golden_task(name):
    """A golden file's `# task:` as the CLI takes it: a relative .toml path is
    relative to the source tree (as in tests/compiler/test_util.h)."""
    if name.endswith(".toml") and not pathlib.Path(name).is_absolute():
        return str(SOURCE_DIR / name)
    return name


def golden_files():
    """(path, task id) for every golden reward file (.py)."""
    out = []
    for path in sorted(GOLDEN_DIR.glob("*.py")):
        m = re.search(rb"#\s*task:\s*(\S+)", path.read_bytes())
        out.append((path, golden_task(m.group(1).decode()) if m else DEFAULT_GOLDEN_TASK))
    return out


def run_cli(*args, check=True):
    r = subprocess.run([rewardc_bin(), *map(str, args)], capture_output=True)
    if check and r.returncode not in (0, 1):
        raise AssertionError(f"rewardc {' '.join(map(str, args))} exited {r.returncode}: {r.stderr.decode()}")
    return r


def cli_json(*args):
    return json.loads(run_cli(*args).stdout)


def random_obs(task, n, rng, special=0.0):
    """Random observations for every observable of task: (n,) or (n, dim) float64.

    With special > 0, that fraction of the values is NaN, inf or -inf.
    """
    obs = {}
    for o in task.observables:
        x = rng.normal(0.0, 2.0, size=(n, o.dim))
        if o.kind == "quaternion":
            x /= np.linalg.norm(x, axis=1, keepdims=True)
        if special > 0:
            mask = rng.random(x.shape) < special
            x[mask] = rng.choice([np.nan, np.inf, -np.inf], size=int(mask.sum()))
        obs[o.name] = x[:, 0].copy() if o.dim == 1 else x
    return obs


def json_number(x):
    return {"nan": float("nan"), "inf": float("inf"), "-inf": float("-inf")}.get(x, x) if isinstance(x, str) else x


def obs_to_json(obs):
    def enc(v):
        v = float(v)
        if np.isnan(v):
            return "nan"
        if np.isinf(v):
            return "inf" if v > 0 else "-inf"
        return v

    names = list(obs)
    n = len(obs[names[0]])
    envs = []
    for e in range(n):
        env = {}
        for name in names:
            row = np.asarray(obs[name][e])
            env[name] = enc(row) if row.ndim == 0 else [enc(v) for v in row]
        envs.append(env)
    return envs


def same_values(a, b):
    """Equal as doubles: NaN where the other is NaN, -0.0 apart from 0.0."""
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    return a.shape == b.shape and bool(
        np.all((a == b) & (np.signbit(a) == np.signbit(b)) | (np.isnan(a) & np.isnan(b)))
    )


@pytest.fixture
def hovering():
    import rewardc

    return rewardc.Task("quadcopter/hovering")
