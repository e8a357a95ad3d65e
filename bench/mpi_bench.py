#!/usr/bin/env python3
"""The design loop's candidates on MPI ranks vs one process.

Runs `rewardc design --samples 4 --iterations 0` on quadcopter/hovering with
four recorded answers (`--llm replay:`, no model is asked) three times:

  one process, --threads 2             (candidates one after another, PPO on 2 threads)
  one process, --threads 1             (candidates one after another, 1 thread)
  mpirun -n 2 --oversubscribe, --threads 1  (two 1-thread trainings side by side)

(--no-one-thread leaves out the second). Against the first, two ranks win
only what PPO loses by splitting a training over two threads; against the
second, what a second core gives (docs/mpi.md, "What a round costs").

and prints wall time, CPU time (user + system of rewardc and its ranks), the
machine's load average before and after each run, whether the two sessions
hold the same files (timing fields and session.json's thread count left
out), and the messaging cost per work
item from REWARDC_DIST_STATS (round trip seen by rank 0 minus the worker's own
time: encoding, MPI transfer, polling latency, decoding) against the training
it carries. Writes mpi_bench.json.

With --tune it measures the tuner instead: `rewardc tune --schedule full
--starts 2` (two NLopt searches in lock-step, a round's two points one batch)
of a two-weight hovering reward, one process --threads 1 against mpirun -n 2
--threads 1, the same table, whether tune.json, tuned.py and history.csv are
the same (clock readings left out), and the messaging per item.

Usage: bench/mpi_bench.py [--build build] [--steps 131072] [--trials 20] [--no-one-thread]
                          [--json mpi_bench.json]
       bench/mpi_bench.py --tune [--budget 7] [--steps ...] [--trials ...] [--json ...]
Needs a build with MPI (REWARDC_MPI) and mpirun on PATH.
"""
import argparse
import json
import os
import pathlib
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

ANSWERS = [
    "    return 1.0 / (1.0 + np.linalg.norm(target_pos - copter_pos))\n",
    "    return -np.linalg.norm(target_pos - copter_pos)\n",
    "    d = np.linalg.norm(target_pos - copter_pos)\n    return np.exp(-d)\n",
    "    d = np.linalg.norm(target_pos - copter_pos)\n    return np.exp(-2.0 * d)\n",
]
TUNED_REWARD = (
    "import numpy as np\n\n"
    "def reward_function(copter_pos, target_pos):\n"
    "    d = np.linalg.norm(target_pos - copter_pos)\n"
    "    return 2.0 * np.exp(-d) - 0.1 * d\n")
TIMING_KEYS = {"wall_time_seconds", "steps_per_second", "timings_seconds", "design_train_seconds", "seconds"}


def write_answers(root):
    for i, body in enumerate(ANSWERS):
        d = root / f"round-{i + 1:03d}-initial"
        d.mkdir(parents=True)
        (d / "answer.txt").write_text(
            "Here it is.\n\n```python\nimport numpy as np\n\n"
            "def reward_function(copter_pos, target_pos):\n" + body + "```\n")


def tree(root):
    files = {}
    for p in sorted(root.rglob("*")):
        if not p.is_file() or p.name in ("timings.json", "report.html"):
            continue
        data = p.read_bytes()
        if p.name in ("summary.json", "usage.json", "session.json"):
            j = json.loads(data)
            for k in TIMING_KEYS | ({"threads"} if p.name == "session.json" else set()):
                j.pop(k, None)
            data = json.dumps(j, sort_keys=True).encode()
        files[str(p.relative_to(root))] = data
    return files


def tune_tree(root):
    """tune.json, tuned.py and history.csv without clock readings."""
    files = {}
    for p in sorted(root.iterdir()):
        if p.name == "tune.json":
            j = json.loads(p.read_text())
            j.pop("wall_seconds", None)
            for h in j["history"]:
                h.pop("seconds", None)
            files[p.name] = json.dumps(j, sort_keys=True)
        elif p.name == "history.csv":
            lines = p.read_text().splitlines()
            col = lines[0].split(",").index("seconds")
            files[p.name] = "\n".join(",".join(c for k, c in enumerate(l.split(",")) if k != col)
                                      for l in lines)
        elif p.name == "tuned.py":
            files[p.name] = p.read_text()
    return files


def run(cmd, env):
    load_before = os.getloadavg()
    usage_before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.monotonic()
    proc = subprocess.run(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    wall = time.monotonic() - start
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode != 0:
        sys.exit(f"mpi_bench: {' '.join(cmd)} failed ({proc.returncode}):\n{proc.stdout}")
    cpu = (usage.ru_utime - usage_before.ru_utime) + (usage.ru_stime - usage_before.ru_stime)
    return {"wall_seconds": wall, "cpu_seconds": cpu, "load_before": load_before, "load_after": os.getloadavg()}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--build", default="build")
    ap.add_argument("--steps", type=int, default=131072)
    ap.add_argument("--trials", type=int, default=20)
    ap.add_argument("--no-one-thread", action="store_true",
                    help="leave out the one-process --threads 1 run")
    ap.add_argument("--json", default="mpi_bench.json")
    ap.add_argument("--tune", action="store_true",
                    help="measure tune --schedule full --starts 2 instead of design")
    ap.add_argument("--budget", type=int, default=7, help="--tune: full trainings of the search")
    a = ap.parse_args()
    rewardc = str(pathlib.Path(a.build).resolve() / "rewardc")
    mpirun = shutil.which("mpirun")
    if mpirun is None:
        sys.exit("mpi_bench: no mpirun on PATH")
    work = pathlib.Path(tempfile.mkdtemp(prefix="mpi_bench_"))
    answers = work / "answers"
    write_answers(answers)
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
    stats = work / "stats.jsonl"

    if a.tune:
        return bench_tune(a, rewardc, mpirun, work, env, stats)

    def design(out, threads):
        return [rewardc, "design", "--task", "quadcopter/hovering", "--llm", f"replay:{answers}",
                "--samples", "4", "--iterations", "0", "--steps", str(a.steps), "--trials",
                str(a.trials), "--threads", str(threads), "--quiet", "--out", str(work / out)]

    one = run(["nice"] + design("one", 2), env)
    single = None if a.no_one_thread else run(["nice"] + design("single", 1), env)
    ranks = run(["nice", mpirun, "-n", "2", "--oversubscribe"] + design("mpi", 1),
                dict(env, REWARDC_DIST_STATS=str(stats)))
    same = tree(work / "one") == tree(work / "mpi")
    if single is not None:
        same = same and tree(work / "single") == tree(work / "mpi")

    items, overhead_ms, share = messaging(stats)
    result = {
        "task": "quadcopter/hovering", "candidates": 4, "steps": a.steps, "eval_trials": a.trials,
        "one_process_2_threads": one, "one_process_1_thread": single,
        "mpirun_2_ranks_1_thread": ranks,
        "wall_ratio": one["wall_seconds"] / ranks["wall_seconds"],
        "wall_ratio_1_thread": single["wall_seconds"] / ranks["wall_seconds"] if single else None,
        "cpu_ratio": one["cpu_seconds"] / ranks["cpu_seconds"],
        "same_files": same,
        "worker_items": items,
        "overhead_ms_mean": statistics.mean(overhead_ms) if overhead_ms else None,
        "overhead_share_mean": statistics.mean(share) if share else None,
        "cpu_count": os.cpu_count(),
    }
    pathlib.Path(a.json).write_text(json.dumps(result, indent=2) + "\n")

    print(f"4 candidates of quadcopter/hovering, {a.steps} steps each, {a.trials} evaluation trials "
          f"({os.cpu_count()} cores)")
    print(f"{'run':<34} {'wall s':>8} {'CPU s':>8}  load before -> after (1 min)")
    rows = [("one process, --threads 2", one)]
    if single is not None:
        rows.append(("one process, --threads 1", single))
    rows.append(("mpirun -n 2, --threads 1", ranks))
    for name, r in rows:
        print(f"{name:<34} {r['wall_seconds']:>8.2f} {r['cpu_seconds']:>8.2f}  "
              f"{r['load_before'][0]:.2f} -> {r['load_after'][0]:.2f}")
    print(f"wall ratio (one process / mpirun): {result['wall_ratio']:.2f}x against --threads 2"
          + (f", {result['wall_ratio_1_thread']:.2f}x against --threads 1" if single else "")
          + f"; CPU ratio {result['cpu_ratio']:.2f}x")
    print(f"same session files: {'yes' if same else 'NO'}")
    for i, ms in zip(items, overhead_ms):
        print(f"item {i['index']} on rank {i['rank']}: sent {i['item_bytes']} B, got {i['result_bytes']} B, "
              f"worker {i['run_seconds']:.2f} s, messaging {ms:.1f} ms "
              f"({100 * ms / 1000 / i['run_seconds']:.2f} %)")
    return wrap_up(a, result, work, same, "sessions")


def wrap_up(a, result, work, same, what):
    """The messaging line, the JSON's name; the work folder goes when the runs agree."""
    if result["overhead_ms_mean"] is not None:
        print(f"messaging per item ({len(result['worker_items'])} worker items): mean "
              f"{result['overhead_ms_mean']:.1f} ms, {100 * result['overhead_share_mean']:.2f} % "
              f"of the item's own time")
    print(f"wrote {a.json}")
    if same:
        shutil.rmtree(work)
    else:
        print(f"the {what} differ: kept in {work}")
    return 0 if same else 1


def messaging(stats):
    items = [json.loads(line) for line in stats.read_text().splitlines()] if stats.exists() else []
    overhead_ms = [1000 * (i["round_trip_seconds"] - i["run_seconds"]) for i in items]
    share = [(i["round_trip_seconds"] - i["run_seconds"]) / i["run_seconds"] for i in items if i["run_seconds"] > 0]
    return items, overhead_ms, share


def bench_tune(a, rewardc, mpirun, work, env, stats):
    reward = work / "weighted.py"
    reward.write_text(TUNED_REWARD)

    def tune(out):
        return [rewardc, "tune", "--task", "quadcopter/hovering", "--reward", str(reward),
                "--schedule", "full", "--starts", "2", "--budget", str(a.budget),
                "--steps", str(a.steps), "--trials", str(a.trials), "--threads", "1",
                "--quiet", "--out", str(work / out)]

    one = run(["nice"] + tune("one"), env)
    ranks = run(["nice", mpirun, "-n", "2", "--oversubscribe"] + tune("mpi"),
                dict(env, REWARDC_DIST_STATS=str(stats)))
    same = tune_tree(work / "one") == tune_tree(work / "mpi")
    items, overhead_ms, share = messaging(stats)
    tuned = json.loads((work / "mpi" / "tune.json").read_text())
    result = {
        "task": "quadcopter/hovering", "command": "tune --schedule full --starts 2",
        "budget": a.budget, "steps": a.steps, "eval_trials": a.trials,
        "evaluations": tuned["evaluations"], "termination": tuned["termination"],
        "one_process_1_thread": one, "mpirun_2_ranks_1_thread": ranks,
        "wall_ratio": one["wall_seconds"] / ranks["wall_seconds"],
        "cpu_ratio": one["cpu_seconds"] / ranks["cpu_seconds"],
        "same_files": same, "worker_items": items,
        "overhead_ms_mean": statistics.mean(overhead_ms) if overhead_ms else None,
        "overhead_share_mean": statistics.mean(share) if share else None,
        "cpu_count": os.cpu_count(),
    }
    pathlib.Path(a.json).write_text(json.dumps(result, indent=2) + "\n")
    print(f"tune --schedule full --starts 2 --budget {a.budget} of a two-weight hovering reward, "
          f"{a.steps} steps a training, {a.trials} trials ({os.cpu_count()} cores): "
          f"{tuned['evaluations']} evaluations, {tuned['termination']}")
    print(f"{'run':<34} {'wall s':>8} {'CPU s':>8}  load before -> after (1 min)")
    for name, r in [("one process, --threads 1", one), ("mpirun -n 2, --threads 1", ranks)]:
        print(f"{name:<34} {r['wall_seconds']:>8.2f} {r['cpu_seconds']:>8.2f}  "
              f"{r['load_before'][0]:.2f} -> {r['load_after'][0]:.2f}")
    print(f"wall ratio (one process / mpirun): {result['wall_ratio']:.2f}x; "
          f"CPU ratio {result['cpu_ratio']:.2f}x")
    print(f"same tune.json, tuned.py, history.csv: {'yes' if same else 'NO'}")
    return wrap_up(a, result, work, same, "tunings")


if __name__ == "__main__":
    sys.exit(main())
