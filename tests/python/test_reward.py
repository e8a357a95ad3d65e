"""Reward(obs) gives what `rewardc reward --obs` gives, on random states with
NaN and inf among them, for every array layout the module accepts; the
parameters change, reset and rewrite as `rewardc params` / `rewardc tune`
see them."""

import json
import pathlib
import pickle
import types
import warnings

import numpy as np
import pytest

import rewardc
from conftest import GOLDEN_DIR, cli_json, golden_task, json_number, obs_to_json, random_obs, run_cli, same_values

TASKS = rewardc.tasks()


def cli_reward(path, task, obs, tmp_path):
    obs_file = tmp_path / "obs.json"
    obs_file.write_text(json.dumps(obs_to_json(obs)))
    r = run_cli("reward", path, "--task", task, "--obs", obs_file)
    assert r.returncode == 0, r.stderr.decode()
    out = json.loads(r.stdout)
    rewards = np.array([json_number(x) for x in out["rewards"]], dtype=np.float64)
    comps = {k: np.array([json_number(x) for x in v], dtype=np.float64) for k, v in out["components"].items()}
    return rewards, comps, out["non_finite"]


def clean_golden():
    """Golden rewards without errors (they compile), with their tasks."""
    out = []
    for path in sorted(GOLDEN_DIR.glob("clean_*.py")) + sorted(GOLDEN_DIR.glob("w*.py")):
        text = path.read_text()
        task = "quadcopter/hovering"
        for line in text.splitlines():
            if "# task:" in line:
                task = golden_task(line.split("# task:")[1].strip())
        if not any(d.is_error for d in rewardc.check(text, task)):
            out.append((path, task))
    return out


CASES = [(pathlib.Path(rewardc.Task(t).manual_reward), t) for t in TASKS] + clean_golden()


@pytest.mark.parametrize("path,task", CASES, ids=lambda x: getattr(x, "name", x))
def test_evaluation_equals_the_cli(path, task, tmp_path):
    t = rewardc.Task(task)
    reward = rewardc.compile(pathlib.Path(path), t)
    rng = np.random.default_rng(abs(hash(path.name)) % 2**32)
    # 300 envs: more than two of the interpreter's 128-env chunks
    obs = random_obs(t, 300, rng, special=0.02)
    want, want_parts, want_bad = cli_reward(path, task, obs, tmp_path)
    got, parts = reward(obs)
    assert got.shape == (300,) and got.dtype == np.float64
    assert same_values(got, want)
    assert list(parts) == reward.components
    assert set(parts) == set(want_parts)  # the CLI's JSON object sorts its keys
    for name in parts:
        assert same_values(parts[name], want_parts[name]), name
    assert reward.non_finite == want_bad


@pytest.fixture(scope="module")
def native_cache(tmp_path_factory):
    """A kernel cache of this file's own, shared by its tests."""
    return tmp_path_factory.mktemp("native-cache")


def compile_tier(task, native, cache, monkeypatch):
    if not native:
        return rewardc.compile(pathlib.Path(task.manual_reward), task)
    monkeypatch.setenv("REWARDC_CACHE_DIR", str(cache))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        reward = rewardc.compile(pathlib.Path(task.manual_reward), task, native=True)
    if not reward.native:
        pytest.skip(f"no native kernel here: {reward.native_error}")
    return reward


# vec3, vec4 and (walking_to_target's actions) vec12 fields. float64 arrays
# are read in place whatever their strides, float32 ones converted: every
# layout must give the bits of component-major input (column-major (N, k):
# each component one contiguous run, the program's own batch order), on
# both tiers.
@pytest.mark.parametrize("native", [False, True], ids=["interpreted", "native"])
@pytest.mark.parametrize("task_id", ["quadcopter/hovering", "quadruped/walking_to_target"])
def test_layouts_give_the_same_values(task_id, native, native_cache, monkeypatch):
    task = rewardc.Task(task_id)
    reward = compile_tier(task, native, native_cache, monkeypatch)
    rng = np.random.default_rng(3)
    obs = random_obs(task, 300, rng, special=0.01)  # 300: a partial third chunk
    want, want_parts = reward({k: np.asfortranarray(v) for k, v in obs.items()})
    interpreted = rewardc.compile(pathlib.Path(task.manual_reward), task)
    assert same_values(interpreted(obs)[0], want)

    def same(o):
        got, parts = reward(o)
        assert same_values(got, want)
        for k in parts:
            assert same_values(parts[k], want_parts[k])

    same(obs)  # C-contiguous (row-major)
    same({k: np.ascontiguousarray(np.repeat(v, 2, axis=0)[::2]) for k, v in obs.items()})
    same({k: np.repeat(v, 2, axis=0)[::2] for k, v in obs.items()})  # row stride 2
    same({k: np.ascontiguousarray(v[::-1])[::-1] for k, v in obs.items()})  # negative strides
    padded = {k: np.concatenate([v, np.zeros_like(v)], axis=1) if v.ndim == 2 else v for k, v in obs.items()}
    same({k: v[:, : obs[k].shape[1]] if v.ndim == 2 else v for k, v in padded.items()})  # column slices
    same({k: np.ascontiguousarray(v[:, ::-1])[:, ::-1] if v.ndim == 2 else v for k, v in obs.items()})  # columns backwards
    same({k: np.ascontiguousarray(v.T).T if v.ndim == 2 else v for k, v in obs.items()})  # column-major copy
    same({k: v.astype(">f8") for k, v in obs.items()})  # big-endian
    same({k: v.tolist() for k, v in obs.items()})  # lists
    # one structured block: every observable a slice of the same (N, total) array, as a simulator might hand it
    block = np.concatenate([v.reshape(len(v), -1) for v in obs.values()], axis=1)
    sliced, at = {}, 0
    for k, v in obs.items():
        width = 1 if v.ndim == 1 else v.shape[1]
        sliced[k] = block[:, at] if v.ndim == 1 else block[:, at : at + width]
        at += width
    same(sliced)
    # float32 and float64 mixed: the float32 values as float64, read in place beside converted ones
    obs32 = {k: v.astype(np.float32) for k, v in obs.items()}
    want32 = reward({k: np.asfortranarray(v.astype(np.float64)) for k, v in obs32.items()})[0]
    mixed = dict(obs32)
    first = reward.observables[0]
    mixed[first] = obs32[first].astype(np.float64)
    assert same_values(reward(mixed)[0], want32)

    class TensorLike:  # a CPU tensor: converts through __array__
        def __init__(self, a):
            self.a = a

        def __array__(self, dtype=None):
            return self.a if dtype is None else self.a.astype(dtype)

    same({k: TensorLike(v) for k, v in obs.items()})
    # only what the reward reads
    same({k: obs[k] for k in reward.observables})


@pytest.mark.parametrize("task_id", ["quadcopter/hovering", "quadruped/walking_to_target"])
def test_float32_is_read_as_its_float64_values(task_id):
    task = rewardc.Task(task_id)
    reward = rewardc.compile(pathlib.Path(task.manual_reward), task)
    obs = random_obs(task, 150, np.random.default_rng(4))
    obs32 = {k: v.astype(np.float32) for k, v in obs.items()}
    got, _ = reward(obs32)
    want, _ = reward({k: v.astype(np.float64) for k, v in obs32.items()})
    assert same_values(got, want)
    # mixed dtypes, column-major and row-strided float32
    mixed = {k: np.asfortranarray(v) for k, v in obs32.items()}
    first = reward.observables[0]
    mixed[first] = obs32[first].astype(np.float64)
    assert same_values(reward(mixed)[0], want)
    strided = {k: np.repeat(v, 3, axis=0)[::3] for k, v in obs32.items()}
    assert same_values(reward(strided)[0], want)


def scalar_task(tmp_path):
    """quadcopter/hovering with a scalar observable `gust` added (no shipped task has one)."""
    text = pathlib.Path(rewardc.Task("quadcopter/hovering").path).read_text()
    text = "\n".join(line for line in text.splitlines() if not line.startswith("manual_reward"))
    text = text.replace('id = "quadcopter/hovering"', 'id = "quadcopter/gusty"')
    text += '\n[[observables]]\nname = "gust"\ntype = "float"\nunit = "m/s"\nmeaning = "wind speed"\n'
    path = tmp_path / "quadcopter" / "gusty.toml"  # a task file's id matches its place
    path.parent.mkdir()
    path.write_text(text)
    return path


def test_scalar_observables_as_n_or_n_by_1(tmp_path):
    task_path = scalar_task(tmp_path)
    t = rewardc.Task(task_path)
    assert t.observable("gust").shape == () and t.observable("gust").dim == 1
    src = tmp_path / "r.py"
    src.write_text("def reward_function(gust, copter_pos):\n    return 2.0 * gust - copter_pos[2]\n")
    reward = rewardc.compile(src, t)
    rng = np.random.default_rng(10)
    obs = random_obs(t, 40, rng, special=0.05)
    assert obs["gust"].shape == (40,)
    want, _, _ = cli_reward(src, str(task_path), obs, tmp_path)
    assert same_values(reward(obs)[0], want)
    as_column = dict(obs, gust=obs["gust"][:, None])
    assert same_values(reward(as_column)[0], want)
    with pytest.raises(ValueError, match=r"observable `gust` must have shape \(N,\) or \(N, 1\), got \(40, 2\)"):
        reward(dict(obs, gust=np.zeros((40, 2))))


def test_batch_sizes(hovering):
    reward = rewardc.compile(pathlib.Path(hovering.manual_reward), hovering)
    rng = np.random.default_rng(5)
    big = random_obs(hovering, 1000, rng)
    want, _ = reward(big)
    for n in (0, 1, 127, 128, 129, 513):
        got, parts = reward({k: v[:n] for k, v in big.items()})
        assert got.shape == (n,) and all(p.shape == (n,) for p in parts.values())
        assert same_values(got, want[:n])


def test_results_are_new_arrays(hovering):
    reward = rewardc.compile(pathlib.Path(hovering.manual_reward), hovering)
    obs = random_obs(hovering, 10, np.random.default_rng(6))
    a, pa = reward(obs)
    b, pb = reward(obs)
    a[:] = 0
    pa["distance_reward"][:] = 0
    assert not np.shares_memory(a, b) and b.any()
    assert not np.shares_memory(pa["distance_reward"], pb["distance_reward"])


def test_native_tier_matches(hovering, tmp_path, monkeypatch):
    monkeypatch.setenv("REWARDC_CACHE_DIR", str(tmp_path))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        native = rewardc.compile(pathlib.Path(hovering.manual_reward), hovering, native=True)
    if not native.native:
        assert caught and "no native kernel" in str(caught[0].message)
        pytest.skip(f"no native kernel here: {native.native_error}")
    interpreted = rewardc.compile(pathlib.Path(hovering.manual_reward), hovering)
    obs = random_obs(hovering, 300, np.random.default_rng(7), special=0.02)
    a, pa = native(obs)
    b, pb = interpreted(obs)
    assert same_values(a, b) and all(same_values(pa[k], pb[k]) for k in pa)
    assert "native" in repr(native)


def test_compile_error_carries_diagnostics(hovering):
    src = "def reward_function(copter_pos):\n    return copter_pos[0] + nope + 1.0\n"
    with pytest.raises(rewardc.CompileError) as e:
        rewardc.compile(src, hovering, filename="bad.py")
    assert isinstance(e.value, ValueError)
    assert [d.code for d in e.value.diagnostics] == ["E0101"]
    assert "bad.py:2:28: error[E0101]: unknown name `nope`" in str(e.value)
    assert e.value.diagnostics == rewardc.check(src, hovering, filename="bad.py")


def test_reward_attributes(hovering):
    reward = rewardc.compile(pathlib.Path(hovering.manual_reward), hovering)
    assert reward.task == hovering
    assert reward.filename == hovering.manual_reward
    assert reward.source == open(hovering.manual_reward).read()
    assert reward.observables == ["copter_pos", "target_pos", "copter_angvels", "actions"]
    assert reward.warnings == []
    assert "copter_pos[0]" in reward.dump()
    assert set(reward.component_signs.values()) == {1}  # a dict of components: values as they are
    terms = rewardc.compile("def reward_function(copter_pos, actions):\n    a = copter_pos[2]\n    b = actions[0]\n"
                            "    return a - 2.0 * b\n", hovering)
    assert terms.component_signs == {"a": 1, "2.0 * b": -1}
    obs = {"copter_pos": np.array([[0.0, 0.0, 3.0]]), "actions": np.array([[0.5, 0, 0, 0]])}
    total, parts = terms(obs)
    assert total[0] == sum(terms.component_signs[k] * v[0] for k, v in parts.items())
    warned = rewardc.compile("def reward_function(copter_pos, actions):\n    return -copter_pos[2]\n", hovering)
    assert "W0101" in [d.code for d in warned.warnings]
    assert not any(d.is_error for d in warned.warnings)


# --- parameters ---------------------------------------------------------------


def test_params_equal_the_cli(hovering):
    path = hovering.manual_reward
    reward = rewardc.compile(pathlib.Path(path), hovering)
    want = cli_json("params", path, "--task", hovering.id, "--format", "json")["params"]
    keys = ("name", "role", "value", "line", "column", "compared_with")
    got = [{k: getattr(p, k) for k in keys} for p in reward.params]
    assert got == [{k: w[k] for k in keys} for w in want]
    assert any(p.compared_with for p in reward.params)  # the manual reward's height band
    assert all(p.at == f"{p.line}:{p.column}" for p in reward.params)


def test_set_params_changes_results_without_recompiling(hovering):
    reward = rewardc.compile(pathlib.Path(hovering.manual_reward), hovering)
    obs = random_obs(hovering, 64, np.random.default_rng(8))
    before, _ = reward(obs)
    first, second = reward.params[0], reward.params[1]
    reward.set_params({first.at: first.value * 2, f"{second.role}@{second.at}": 0.25})
    assert reward.params[0].value == first.value * 2 and reward.params[1].value == 0.25
    assert reward.params[0].original == first.original
    changed, _ = reward(obs)
    assert not np.array_equal(changed, before)
    # the rewritten source compiles to the same numbers
    text = reward.source_with_params()
    assert text != reward.source
    again = rewardc.compile(text, hovering)
    assert same_values(again(obs)[0], changed)
    assert [p.value for p in again.params] == [p.value for p in reward.params]
    reward.reset_params()
    assert same_values(reward(obs)[0], before)
    assert reward.source_with_params() == reward.source


def test_set_params_by_name():
    src = "def reward_function(copter_pos, target_pos):\n    w_dist = 2.0\n    return -w_dist * np.linalg.norm(copter_pos - target_pos)\n"
    reward = rewardc.compile(src, "quadcopter/hovering")
    assert [p.name for p in reward.params] == ["w_dist"]
    reward.set_params(types.MappingProxyType({"w_dist": np.float32(3)}))  # any mapping, any number
    assert "w_dist = 3.0" in reward.source_with_params()
    obs = {"copter_pos": np.array([[1.0, 0, 0]]), "target_pos": np.zeros((1, 3))}
    assert reward(obs)[0][0] == -3.0


def test_set_params_errors_change_nothing(hovering):
    reward = rewardc.compile(pathlib.Path(hovering.manual_reward), hovering)
    values = [p.value for p in reward.params]
    first = reward.params[0]
    with pytest.raises(ValueError, match="no parameter `bogus`"):
        reward.set_params({first.at: 9.0, "bogus": 1.0})
    with pytest.raises(ValueError, match="must be finite"):
        reward.set_params({first.at: float("nan")})
    with pytest.raises(TypeError, match="must be a number"):
        reward.set_params({first.at: "a lot"})
    with pytest.raises(TypeError, match="must be a number"):
        reward.set_params({first.at: "3"})
    with pytest.raises(TypeError):
        reward.set_params([1, 2])
    assert [p.value for p in reward.params] == values


def test_pickle_keeps_params(hovering):
    reward = rewardc.compile(pathlib.Path(hovering.manual_reward), hovering)
    reward.set_params({reward.params[0].at: 7.5})
    copy = pickle.loads(pickle.dumps(reward))
    obs = random_obs(hovering, 20, np.random.default_rng(9))
    assert same_values(copy(obs)[0], reward(obs)[0])
    assert copy.params[0].value == 7.5 and copy.filename == reward.filename
