"""The Python module's overhead: each manual reward on N envs through
rewardc.Reward against the same Evaluate call in C++ given the same arrays
in the same layout (goal <= 1.2x, the array hand-over included) and against
the same reward in numpy on the same arrays (goal: the module >= 3x
faster), interpreted and with the native kernel; VecEnv.step against the
same control step in C++ (goal <= 1.3x).

Usage (from the repository root, after building):
  PYTHONPATH=build/python /usr/bin/python3 bench/module_bench.py [--n 4096]
      [--rounds 3] [--ref build/bench/module_bench_ref] [--json module_bench.json]

Layouts, each compared with the C++ call on the same one:
  row-major   C-contiguous float64 (N, dim) arrays, what a Python caller
              has; the C++ side reads the same values row-major, in place
              through runtime::ObsColumns (as the module passes them).
  col-major   the same arrays in Fortran order (each component one
              contiguous run); the C++ side is the simulators' own
              component-major ObsBatch.
"layout" is the C++ call on row-major arrays over the C++ call on the
batch: what the row-major layout costs without the module. f32 is the
module on float32 row-major arrays (converted into a batch). The numpy
formulas (bench/lower_bench.py's) run on the row-major arrays; np/int and
np/nat are numpy over the module (row-major), interpreted and native. The
last column is what the module adds to a call on one env (module minus
C++, N = 1), the part of its cost that does not grow with N.

The C++ and the module sides are measured in turn, --rounds times (the
C++ program, then every module call, per round). The table gives each
time's best over the rounds, each ratio of those best times, and in
brackets the least and the largest of the rounds' own ratios (both sides
of one of those met the same load). Times are CPU time of the calling thread
per call (time.thread_time here, CLOCK_THREAD_CPUTIME_ID in
bench/module_bench_ref.cc), each the best of 7 runs of about 20 ms;
wall-clock times, every round's figures and the load average go into the
JSON.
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


def module_times(reward, native, batched, kwargs, obs, obs32):
    """One round of the module's side for one task: CPU us per call."""
    obs_f = {k: np.asfortranarray(v) for k, v in obs.items()}
    one = {k: v[:1] for k, v in obs.items()}
    cpu, wall = timed(lambda: reward(obs))
    numpy_cpu, numpy_wall = timed(lambda: batched(**kwargs))
    t = {
        "module_cpu_us": cpu,
        "module_wall_us": wall,
        "module_column_major_cpu_us": timed(lambda: reward(obs_f))[0],
        "module_float32_cpu_us": timed(lambda: reward(obs32))[0],
        "module_one_env_cpu_us": timed(lambda: reward(one))[0],
        "numpy_cpu_us": numpy_cpu,
        "numpy_wall_us": numpy_wall,
        "module_native_cpu_us": float("nan"),
        "module_native_column_major_cpu_us": float("nan"),
    }
    if native.native:
        t["module_native_cpu_us"] = timed(lambda: native(obs))[0]
        t["module_native_column_major_cpu_us"] = timed(lambda: native(obs_f))[0]
    return t


def ratios(cpp, cpp_one, mod):
    """The ratios of one round (C++ and module measured in that round)."""
    nan = float("nan")
    return {
        # same layout on both sides
        "module_over_cpp_row_major": mod["module_cpu_us"] / cpp["row_major_cpu_us"],
        "module_over_cpp_column_major": mod["module_column_major_cpu_us"] / cpp["cpu_us"],
        "native_module_over_cpp_row_major":
            mod["module_native_cpu_us"] / cpp.get("native_row_major_cpu_us", nan),
        "native_module_over_cpp_column_major":
            mod["module_native_column_major_cpu_us"] / cpp.get("native_cpu_us", nan),
        # the module on row-major arrays over C++ on the batch (hand-over and layout)
        "module_row_major_over_cpp_batch": mod["module_cpu_us"] / cpp["cpu_us"],
        "native_module_row_major_over_cpp_batch":
            mod["module_native_cpu_us"] / cpp.get("native_cpu_us", nan),
        # what the layout costs C++ itself
        "cpp_row_major_over_batch": cpp["row_major_cpu_us"] / cpp["cpu_us"],
        "native_cpp_row_major_over_batch":
            cpp.get("native_row_major_cpu_us", nan) / cpp.get("native_cpu_us", nan),
        "numpy_over_module": mod["numpy_cpu_us"] / mod["module_cpu_us"],
        "numpy_over_module_native": mod["numpy_cpu_us"] / mod["module_native_cpu_us"],
        "module_fixed_cost_us": mod["module_one_env_cpu_us"] - cpp_one["cpu_us"],
    }


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=4096)
    parser.add_argument("--rounds", type=int, default=3)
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

    lower_bench = load_lower_bench()
    rng = np.random.default_rng(7)
    setups = []
    for task_id in rewardc.tasks():
        task = rewardc.Task(task_id)
        reward = rewardc.compile(pathlib.Path(task.manual_reward), task)
        native = rewardc.compile(pathlib.Path(task.manual_reward), task, native=True)
        obs = observations(task, n, rng)
        obs32 = {k: v.astype(np.float32) for k, v in obs.items()}
        batched = lower_bench.BATCHED[task_id]
        kwargs = {p: obs[p] for p in manual_parameters(task.manual_reward)}
        got = reward(obs)[0]
        want = batched(**kwargs)[0]
        assert np.allclose(got, want, rtol=1e-9, atol=1e-9), task_id
        assert np.array_equal(native(obs)[0], got, equal_nan=True), task_id
        setups.append((task_id, reward, native, batched, kwargs, obs, obs32))

    # C++ then the module, round after round, so that both sides of a
    # ratio meet the same load
    rounds = []
    for r in range(args.rounds):
        ref, ref_one = run_ref(n), run_ref(1)  # the fixed cost of a call: one env
        per_task = {}
        for task_id, reward, native, batched, kwargs, obs, obs32 in setups:
            cpp, cpp_one = ref["rewards"][task_id], ref_one["rewards"][task_id]
            mod = module_times(reward, native, batched, kwargs, obs, obs32)
            per_task[task_id] = {"cpp": cpp, "cpp_one_env": cpp_one, "module": mod,
                                 "ratios": ratios(cpp, cpp_one, mod)}
        steps = {}
        for label, with_reward, key in (("step, no reward", None, "step"),
                                        ("step + manual reward", "manual", "step_with_reward")):
            env = rewardc.VecEnv("quadcopter/hovering", n, seed=1, reward=with_reward)
            env.reset()
            actions = np.zeros((n, env.act_dim), np.float32)
            cpu, wall = timed(lambda: env.step(actions))
            steps[label] = {"cpp_cpu_us": ref[key]["cpu_us"], "cpp_wall_us": ref[key]["wall_us"],
                            "vecenv_cpu_us": cpu, "vecenv_wall_us": wall,
                            "vecenv_over_cpp": cpu / ref[key]["cpu_us"]}
        rounds.append({"rewards": per_task, "steps": steps, "load_average": os.getloadavg()})
        print(f"round {r + 1} of {args.rounds} done (load {os.getloadavg()[0]:.2f})", flush=True)

    def best(task_id, side, key):
        return min(rd["rewards"][task_id][side][key] for rd in rounds)

    def spread(task_id, key):
        """(the ratio of the best times over all rounds, min and max of the per-round ratios)"""
        v = [rd["rewards"][task_id]["ratios"][key] for rd in rounds]
        bests = {side: {k: min(rd["rewards"][task_id][side].get(k, float("nan")) for rd in rounds)
                        for k in rounds[0]["rewards"][task_id][side]}
                 for side in ("cpp", "cpp_one_env", "module")}
        b = ratios(bests["cpp"], bests["cpp_one_env"], bests["module"])[key]
        return b, min(v), max(v)

    print(f"\nN = {n}; CPU us per call of the calling thread (best of {args.rounds} rounds, each the best "
          f"of {REPEATS} runs); ratios: of those best times [min-max of the rounds' own ratios]\n")
    cols = [("interpreted row-major", "row_major_cpu_us", "module_cpu_us", "module_over_cpp_row_major"),
            ("interpreted col-major", "cpu_us", "module_column_major_cpu_us", "module_over_cpp_column_major"),
            ("native row-major", "native_row_major_cpu_us", "module_native_cpu_us",
             "native_module_over_cpp_row_major"),
            ("native col-major", "native_cpu_us", "module_native_column_major_cpu_us",
             "native_module_over_cpp_column_major")]
    head = f"{'reward':<30}"
    for label, *_ in cols:
        head += f" | {label:^27}"
    head += f" | {'layout':>15} {'f32':>6} {'numpy':>6} {'np/int':>16} {'np/nat':>16} {'N=1 +':>6}"
    print(head)
    print(f"{'':<30}" + f" | {'C++':>6} {'module':>6} {'ratio [spread]':<15}" * len(cols) +
          f" | {'C++ rm/batch':>15} {'module':>6} {'':>6}")
    rows = []
    for task_id, *_ in setups:
        line = f"{task_id:<30}"
        row = {"task": task_id, "rounds": [rd["rewards"][task_id] for rd in rounds]}
        for label, cpp_key, mod_key, ratio_key in cols:
            c = min(rd["rewards"][task_id]["cpp"].get(cpp_key, float("nan")) for rd in rounds)
            m = best(task_id, "module", mod_key)
            b, lo, hi = spread(task_id, ratio_key)
            row[ratio_key] = {"best": b, "min": lo, "max": hi}
            row["cpp_" + cpp_key] = c
            row[mod_key] = m
            line += f" | {c:6.1f} {m:6.1f} {b:4.2f} [{lo:4.2f}-{hi:4.2f}]"
        b, lo, hi = spread(task_id, "cpp_row_major_over_batch")
        row["cpp_row_major_over_batch"] = {"best": b, "min": lo, "max": hi}
        line += f" | {b:4.2f} [{lo:4.2f}-{hi:4.2f}]"
        line += f" {best(task_id, 'module', 'module_float32_cpu_us'):6.1f} {best(task_id, 'module', 'numpy_cpu_us'):6.1f}"
        for key in ("numpy_over_module", "numpy_over_module_native"):
            b, lo, hi = spread(task_id, key)
            row[key] = {"best": b, "min": lo, "max": hi}
            line += f" {b:5.2f} [{lo:4.2f}-{hi:4.2f}]"
        # the module on row-major arrays over C++ on the batch: hand-over and layout together
        for key in ("module_row_major_over_cpp_batch", "native_module_row_major_over_cpp_batch",
                    "native_cpp_row_major_over_batch"):
            b, lo, hi = spread(task_id, key)
            row[key] = {"best": b, "min": lo, "max": hi}
        b, lo, hi = spread(task_id, "module_fixed_cost_us")
        row["module_fixed_cost_us"] = {"best": b, "min": lo, "max": hi}
        line += f" {b:6.2f}"
        rows.append(row)
        print(line)

    steps = []
    print(f"\n{'quadcopter/hovering step':<30} {'C++':>8} {'VecEnv':>8} {'Py/C++ [min-max]':>18}")
    for label in rounds[0]["steps"]:
        v = [rd["steps"][label] for rd in rounds]
        cpp = min(x["cpp_cpu_us"] for x in v)
        py = min(x["vecenv_cpu_us"] for x in v)
        r = [x["vecenv_over_cpp"] for x in v]
        steps.append({"case": label, "cpp_cpu_us": cpp, "vecenv_cpu_us": py,
                      "vecenv_over_cpp": {"best": py / cpp, "min": min(r), "max": max(r)}, "rounds": v})
        print(f"{label:<30} {cpp:8.0f} {py:8.0f} {py / cpp:8.2f} [{min(r):.2f}-{max(r):.2f}]")

    load_after = os.getloadavg()
    print(f"\nload average before {load_before[0]:.2f}, after {load_after[0]:.2f} (1 min)")
    doc = {
        "benchmark": "module_bench",
        "num_envs": n,
        "rounds": args.rounds,
        "python": sys.version.split()[0],
        "numpy": np.__version__,
        "gymnasium": rewardc.GYMNASIUM,
        "load_average_before": load_before,
        "load_average_after": load_after,
        "goals": {"module_over_cpp_row_major": "<= 1.2", "module_over_cpp_column_major": "<= 1.2",
                  "numpy_over_module": ">= 3", "vecenv_over_cpp": "<= 1.3"},
        "rewards": rows,
        "steps": steps,
    }
    pathlib.Path(args.json).write_text(json.dumps(doc, indent=2) + "\n")
    print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
