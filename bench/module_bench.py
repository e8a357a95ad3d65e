"""The Python module's overhead: each manual reward on N envs through
rewardc.Reward against the same Evaluate call in C++ (goal <= 1.2x, the
array hand-over included) and against the same reward in numpy on the same
arrays (goal: the module >= 3x faster), interpreted and with the native
kernel; VecEnv.step against the same control step in C++ (goal <= 1.3x).

Usage (from the repository root, after building):
  PYTHONPATH=build/python /usr/bin/python3 bench/module_bench.py [--n 4096]
      [--ref build/bench/module_bench_ref] [--json module_bench.json]

The arrays are C-contiguous float64 (N, dim) (row-major: what a Python
caller has); f32 is the same as float32, F/C++ the same as column-major
arrays (each component one contiguous run, the C++ batch's own layout)
over C++; rm/C++ is the C++ call itself given the row-major arrays (what
the layout costs without the module), over C++. The last column is what the module adds to a call on one env
(module minus C++, N = 1), the part of its cost that does not grow with N.

Times are CPU time of the calling thread per call (time.thread_time here,
CLOCK_THREAD_CPUTIME_ID in bench/module_bench_ref.cc), the best of 7 runs of
about 20 ms; wall-clock times and the load average go into the JSON too.
The numpy formulas are bench/lower_bench.py's.
"""

import argparse
import importlib.util
import json
import os
import pathlib
import subprocess
import sys
import tempfile
import time

import numpy as np

import rewardc

HERE = pathlib.Path(__file__).resolve().parent
REPEATS = 7
RUN_SECONDS = 0.02


def load_lower_bench():
    spec = importlib.util.spec_from_file_location("lower_bench", HERE / "lower_bench.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def timed(call):
    """(best CPU us per call, best wall us per call)."""
    call()
    t0 = time.thread_time()
    call()
    one = max(1e-7, time.thread_time() - t0)
    calls = max(1, int(RUN_SECONDS / one))
    best_cpu = best_wall = float("inf")
    for _ in range(REPEATS):
        c0, w0 = time.thread_time(), time.perf_counter()
        for _ in range(calls):
            call()
        best_cpu = min(best_cpu, 1e6 * (time.thread_time() - c0) / calls)
        best_wall = min(best_wall, 1e6 * (time.perf_counter() - w0) / calls)
    return best_cpu, best_wall


def observations(task, n, rng):
    obs = {}
    for o in task.observables:
        x = rng.normal(0.0, 1.0, size=(n, o.dim))
        if o.kind == "quaternion":
            x /= np.linalg.norm(x, axis=1, keepdims=True)
        obs[o.name] = x if o.dim > 1 else x[:, 0].copy()
    return obs


def manual_parameters(path):
    """The manual reward function's parameter names (its file is the project's own)."""
    namespace = {}
    exec(compile(open(path).read(), path, "exec"), namespace)
    fn = namespace["reward_function"]
    return fn.__code__.co_varnames[: fn.__code__.co_argcount]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=4096)
    parser.add_argument("--ref", default=str(HERE.parent / "build" / "bench" / "module_bench_ref"))
    parser.add_argument("--json", default="module_bench.json")
    args = parser.parse_args()
    n = args.n
    load_before = os.getloadavg()

    def run_ref(envs):
        with tempfile.TemporaryDirectory() as tmp:
            out = pathlib.Path(tmp) / "ref.json"
            subprocess.run([args.ref, str(envs), str(out)], check=True)
            return json.loads(out.read_text())

    ref = run_ref(n)
    ref_one = run_ref(1)  # the fixed cost of a call: the same rewards on one env

    lower_bench = load_lower_bench()
    rng = np.random.default_rng(7)
    rows = []
    print(f"N = {n}; CPU time per call of the calling thread, best of {REPEATS} runs (us)\n")
    print(f"{'':<30} {'interpreted':>26}  {'':>8} {'':>8} {'native kernel':>26}  {'':>8}")
    print(f"{'reward':<30} {'C++':>8} {'module':>8} {'mod/C++':>8}  {'f32':>8} {'F/C++':>8} {'rm/C++':>8} {'C++':>8} "
          f"{'module':>8} {'mod/C++':>8} {'rm/C++':>8}  {'numpy':>8} {'np/int':>7} {'np/nat':>7}  {'N=1 +':>6}")
    for task_id in rewardc.tasks():
        task = rewardc.Task(task_id)
        reward = rewardc.compile(pathlib.Path(task.manual_reward), task)
        obs = observations(task, n, rng)
        obs32 = {k: v.astype(np.float32) for k, v in obs.items()}
        batched = lower_bench.BATCHED[task_id]
        kwargs = {p: obs[p] for p in manual_parameters(task.manual_reward)}
        got = reward(obs)[0]
        want = batched(**kwargs)[0]
        assert np.allclose(got, want, rtol=1e-9, atol=1e-9), task_id
        module_cpu, module_wall = timed(lambda: reward(obs))
        # the arrays in the C++ call's own layout (each component one contiguous run)
        obs_f = {k: np.asfortranarray(v) for k, v in obs.items()}
        colmajor_cpu, _ = timed(lambda: reward(obs_f))
        one = {k: v[:1] for k, v in obs.items()}
        module_one_cpu, _ = timed(lambda: reward(one))
        f32_cpu, _ = timed(lambda: reward(obs32))
        numpy_cpu, numpy_wall = timed(lambda: batched(**kwargs))
        cpp = ref["rewards"][task_id]
        native = rewardc.compile(pathlib.Path(task.manual_reward), task, native=True)
        native_cpu = timed(lambda: native(obs))[0] if native.native else float("nan")
        cpp_native = cpp.get("native_cpu_us", float("nan"))
        row = {
            "task": task_id,
            "cpp_cpu_us": cpp["cpu_us"],
            "cpp_wall_us": cpp["wall_us"],
            "module_cpu_us": module_cpu,
            "module_wall_us": module_wall,
            "module_float32_cpu_us": f32_cpu,
            "module_column_major_cpu_us": colmajor_cpu,
            "module_column_major_over_cpp": colmajor_cpu / cpp["cpu_us"],
            "cpp_row_major_cpu_us": cpp["row_major_cpu_us"],
            "cpp_row_major_over_cpp": cpp["row_major_cpu_us"] / cpp["cpu_us"],
            "cpp_native_cpu_us": cpp_native,
            "cpp_native_row_major_cpu_us": cpp.get("native_row_major_cpu_us", float("nan")),
            "cpp_native_row_major_over_cpp_native": cpp.get("native_row_major_cpu_us", float("nan")) / cpp_native,
            "module_native_cpu_us": native_cpu,
            "numpy_cpu_us": numpy_cpu,
            "numpy_wall_us": numpy_wall,
            "module_over_cpp": module_cpu / cpp["cpu_us"],
            "module_native_over_cpp_native": native_cpu / cpp_native,
            "numpy_over_module": numpy_cpu / module_cpu,
            "numpy_over_module_native": numpy_cpu / native_cpu,
            # one env: what the module adds to any call (C-contiguous arrays)
            "cpp_one_env_cpu_us": ref_one["rewards"][task_id]["cpu_us"],
            "module_one_env_cpu_us": module_one_cpu,
            "module_fixed_cost_us": module_one_cpu - ref_one["rewards"][task_id]["cpu_us"],
        }
        rows.append(row)
        print(f"{task_id:<30} {cpp['cpu_us']:8.1f} {module_cpu:8.1f} {row['module_over_cpp']:8.2f}  {f32_cpu:8.1f} "
              f"{row['module_column_major_over_cpp']:8.2f} {row['cpp_row_major_over_cpp']:8.2f} "
              f"{cpp_native:8.1f} {native_cpu:8.1f} {row['module_native_over_cpp_native']:8.2f} "
              f"{row['cpp_native_row_major_over_cpp_native']:8.2f}  "
              f"{numpy_cpu:8.1f} {row['numpy_over_module']:7.2f} {row['numpy_over_module_native']:7.2f}  "
              f"{row['module_fixed_cost_us']:6.2f}")

    steps = []
    print(f"\n{'quadcopter/hovering step':<30} {'C++':>8} {'VecEnv':>8} {'Py/C++':>8}")
    for label, reward, key in (("step, no reward", None, "step"), ("step + manual reward", "manual", "step_with_reward")):
        env = rewardc.VecEnv("quadcopter/hovering", n, seed=1, reward=reward)
        env.reset()
        actions = np.zeros((n, env.act_dim), np.float32)
        cpu, wall = timed(lambda: env.step(actions))
        cpp = ref[key]
        steps.append({"case": label, "cpp_cpu_us": cpp["cpu_us"], "cpp_wall_us": cpp["wall_us"],
                      "vecenv_cpu_us": cpu, "vecenv_wall_us": wall, "vecenv_over_cpp": cpu / cpp["cpu_us"]})
        print(f"{label:<30} {cpp['cpu_us']:8.0f} {cpu:8.0f} {cpu / cpp['cpu_us']:8.2f}")

    load_after = os.getloadavg()
    print(f"\nload average before {load_before[0]:.2f}, after {load_after[0]:.2f} (1 min)")
    doc = {
        "benchmark": "module_bench",
        "num_envs": n,
        "python": sys.version.split()[0],
        "numpy": np.__version__,
        "gymnasium": rewardc.GYMNASIUM,
        "load_average_before": load_before,
        "load_average_after": load_after,
        "goals": {"module_over_cpp": "<= 1.2", "numpy_over_module": ">= 3", "vecenv_over_cpp": "<= 1.3"},
        "rewards": rows,
        "steps": steps,
    }
    pathlib.Path(args.json).write_text(json.dumps(doc, indent=2) + "\n")
    print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
