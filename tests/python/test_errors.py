"""Bad arrays and bad mappings give the stated errors (ValueError naming the
observable and the shape it needs, TypeError for what is not an array or a
mapping), never a crash; a long run of garbage inputs leaves the reward
working."""

import pathlib

import numpy as np
import pytest

import rewardc
from conftest import random_obs, same_values


@pytest.fixture
def reward(hovering):
    return rewardc.compile(pathlib.Path(hovering.manual_reward), hovering)


@pytest.fixture
def obs(hovering):
    return random_obs(hovering, 8, np.random.default_rng(1))


def test_unknown_name_says_what_is_known(reward, obs):
    with pytest.raises(ValueError) as e:
        reward(dict(obs, copter_poss=obs["copter_pos"]))
    msg = str(e.value)
    assert "`copter_poss` is not an observable of task quadcopter/hovering" in msg
    assert "did you mean `copter_pos`?" in msg and "`copter_linvels`" in msg


def test_missing_observable_names_it_and_its_shape(reward, obs):
    del obs["copter_pos"], obs["actions"]
    with pytest.raises(ValueError, match=r"missing observables the reward reads: `copter_pos` \(N, 3\), `actions` \(N, 4\)"):
        reward(obs)


def test_unread_observables_may_be_left_out(reward, obs):
    del obs["copter_rot"], obs["copter_linvels"]
    reward(obs)


@pytest.mark.parametrize(
    "value,shape",
    [
        (np.zeros((8, 2)), r"\(8, 2\)"),
        (np.zeros((8,)), r"\(8,\)"),
        (np.zeros((8, 3, 1)), r"\(8, 3, 1\)"),
        (np.zeros((3, 8)), r"\(3, 8\)"),
        (np.float64(1.0), r"\(\)"),
        (np.zeros((8, 4)), r"\(8, 4\)"),
    ],
)
def test_wrong_shape_names_the_expected_shape(reward, obs, value, shape):
    with pytest.raises(ValueError, match=r"observable `copter_pos` must have shape \(N, 3\), got " + shape):
        reward(dict(obs, copter_pos=value))


def test_rows_must_agree(reward, obs):
    with pytest.raises(ValueError, match=r"has 7 rows but `.*` has 8: every array needs one row per env"):
        reward(dict(obs, actions=obs["actions"][:7]))


@pytest.mark.parametrize("dtype", [np.int64, np.int32, np.bool_, np.complex128, np.float16, object, "U3"])
def test_wrong_dtype_names_it(reward, obs, dtype):
    with pytest.raises(ValueError, match=r"observable `target_pos` has dtype .*; expected float64 or float32"):
        reward(dict(obs, target_pos=obs["target_pos"].astype(dtype)))


def test_unconvertible_values_are_type_errors(reward, obs):
    with pytest.raises(TypeError, match="observable `copter_pos` cannot be read as an array"):
        reward(dict(obs, copter_pos=[[1.0, 2.0, 3.0], [1.0]]))  # ragged
    with pytest.raises(ValueError, match="observable `copter_pos` has dtype object"):
        reward(dict(obs, copter_pos=None))

    class Broken:
        def __array__(self, dtype=None):
            raise RuntimeError("no data here")

    with pytest.raises(TypeError, match="no data here"):
        reward(dict(obs, copter_pos=Broken()))


def test_obs_must_be_a_mapping_of_names(reward, obs):
    with pytest.raises(TypeError, match="obs must be a mapping"):
        reward(list(obs.values()))
    with pytest.raises(TypeError, match="obs must be a mapping"):
        reward(np.zeros((8, 3)))
    with pytest.raises(TypeError, match="obs keys must be observable names"):
        reward({1: obs["copter_pos"]})
    with pytest.raises(ValueError, match="number of envs is unknown"):
        rewardc.compile("def reward_function():\n    return 1.0\n", "quadcopter/hovering")({})


def test_other_mappings_work(reward, obs):
    import types

    want, _ = reward(obs)
    assert same_values(reward(types.MappingProxyType(obs))[0], want)

    class Custom:
        def __init__(self, d):
            self.d = d

        def keys(self):
            return self.d.keys()

        def __getitem__(self, k):
            return self.d[k]

    assert same_values(reward(Custom(obs))[0], want)


def test_garbage_never_crashes(reward, obs):
    rng = np.random.default_rng(2)
    junk = [None, 1, 1.5, "x", b"y", [], {}, [[]], np.zeros(0), np.zeros((0, 3)), np.zeros((8, 0)),
            np.zeros((8, 3), dtype=np.int8), np.empty((8, 3))[:, ::-2], object(), np.zeros((2, 2, 2))]
    names = list(obs) + ["nope", ""]
    for _ in range(2000):
        bad = dict(obs)
        bad[names[rng.integers(len(names))]] = junk[rng.integers(len(junk))]
        try:
            reward(bad)
        except (ValueError, TypeError):
            pass
    want = reward(obs)[0]
    assert want.shape == (8,)
    assert same_values(reward(obs)[0], want)


def test_huge_rows_are_refused_not_crashed(reward, obs):
    with pytest.raises(ValueError, match="too many envs"):
        reward(dict(obs, **{k: np.lib.stride_tricks.as_strided(np.zeros(v.shape[1]), shape=(2**31 + 5, v.shape[1]), strides=(0, 8))
                           for k, v in obs.items()}))
