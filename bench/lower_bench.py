"""Python baselines for bench/lower_bench: the nine manual rewards in CPython
(one call per env, as the reward file is written) and vectorised with numpy
(one call per batch: the same formula over (N, d) arrays).

Usage: lower_bench.py REQUEST.json RESULT.json
REQUEST: {"tasks": [{"id", "manual": path, "fields": [[name, dim, kind]]}], "ns": [1, 64, 4096]}
RESULT:  {"<task id>": {"<N>": {"cpython_ns": ns per env, "numpy_ns": ns per env}}}
Observations are random (unit quaternions for quat fields); the timings take
the best of several repeats.
"""
import json
import sys
import time

import numpy as np

np.seterr(all="ignore")


def norm(x):
    return np.sqrt(np.sum(x * x, axis=-1))


# --- the manual rewards over (N, d) arrays; each returns (total, [components]) ---

def ball_balancing(ball_pos, ball_vel, tray_pos, tray_rot):
    center = 10.0 / (1.0 + norm(tray_pos - ball_pos))
    velocity = 5.0 / (1.0 + norm(ball_vel))
    rot = np.sqrt(np.square(tray_rot[:, 0] - 1.0) + np.square(tray_rot[:, 1]) + np.square(tray_rot[:, 2])
                  + np.square(tray_rot[:, 3]))
    rotation = 1.0 / (1.0 + rot)
    alive = np.where(ball_pos[:, 2] > 0.4, 1.0, 0.0)
    return center + velocity + rotation + alive, [center, velocity, rotation, alive]


def ball_catching(ball_pos, ball_vel, container_pos):
    distance = norm(container_pos - ball_pos)
    center = 1.0 / (1.0 + 100.0 * distance)
    velocity = 1.0 / (1.0 + 100.0 * norm(ball_vel))
    caught = np.where(distance < 0.03, 0.5, 0.0)
    return center + velocity + caught, [center, velocity, caught]


def ball_pushing(ball_pos, hole_pos, gripper_pos, ball_start_pos):
    distance_xy = norm(hole_pos[:, 0:2] - ball_pos[:, 0:2])
    closeness = np.tanh(3.0 * distance_xy)  # the reward's two tanh(3 d_xy), computed once
    distance_reward = np.where(ball_pos[:, 0] > hole_pos[:, 0], 0.0, 1.0 - closeness)
    moved = norm(ball_pos[:, 0:2] - ball_start_pos[:, 0:2])
    unmoved_penalty = np.where(moved < 0.3, np.tanh(15.0 * (0.3 - moved)), 0.0)
    gripper_reward = 1.0 / (1.0 + norm(gripper_pos - ball_pos) ** 2)
    below = ball_pos[:, 2] < 0.38
    in_hole = np.where((distance_xy < 0.1) & below, 1.0, 0.0)
    falling_penalty = np.where((distance_xy > 0.001) & below, 10.0, 0.0)
    parts = [10.0 * distance_reward, -unmoved_penalty, 100.0 * in_hole, -falling_penalty, gripper_reward,
             -0.1 * closeness]
    return sum(parts[1:], parts[0]), parts


def hovering(copter_pos, target_pos, copter_angvels, actions, wind=None):
    distance_reward = 5.0 / (1.0 + norm(target_pos - copter_pos))
    z = copter_pos[:, 2]
    height_reward = np.where((z >= 0.8) & (z <= 3.0), 1.0, 0.0)
    angular = 0.2 * np.sum(np.abs(copter_angvels), axis=-1)
    action = 0.1 * (1.0 - np.sum(np.abs(actions), axis=-1) / 2.0)
    if wind is None:
        return distance_reward + height_reward - angular - action, [distance_reward, height_reward, -angular, -action]
    wind_reward = np.where(wind[:, 0] <= 0.5, 1.0, 0.0)
    total = distance_reward + height_reward + wind_reward - angular - action
    return total, [distance_reward, height_reward, wind_reward, -angular, -action]


def quad_velocity(copter_pos, target_vel, copter_angvels, actions, copter_linvels):
    velocity = 3.0 / (1.0 + norm(target_vel - copter_linvels))
    height = 0.5 / (1.0 + np.abs(copter_pos[:, 2] - 1.0))
    angular = 0.1 * np.sum(np.abs(copter_angvels), axis=-1)
    action = 0.05 * (1.0 - np.sum(np.abs(actions), axis=-1) / 2.0)
    return velocity + height - angular - action, [velocity, height, -angular, -action]


def wind_field(copter_pos, target_pos, copter_angvels, actions, copter_linvels):
    return hovering(copter_pos, target_pos, copter_angvels, actions, copter_linvels)


def running(robot_pos, robot_linvel, robot_angvel):
    velocity = 1.5 * robot_linvel[:, 0]
    balance = np.where(robot_pos[:, 2] >= 0.5, 0.2, 0.0)
    deviation = 0.5 * np.abs(robot_pos[:, 1]) / 2.0
    yaw = 0.1 * np.abs(robot_angvel[:, 2])
    return velocity + balance - deviation - yaw, [velocity, balance, -deviation, -yaw]


def quadruped_velocity(robot_pos, robot_rot, robot_linvel, target_vel):
    velocity = 2.0 / (1.0 + norm(robot_linvel[:, 0:2] - target_vel[:, 0:2]))
    balance = np.where(robot_pos[:, 2] >= 0.5, 1.0, 0.0)
    rotation = 0.1 * np.abs(robot_rot[:, 1])
    return velocity + balance - rotation, [velocity, balance, -rotation]


def walking(robot_pos, robot_linvel, actions, target_pos):
    distance = 10.0 / (1.0 + norm(robot_pos[:, 0:2] - target_pos[:, 0:2]))
    height = np.where(robot_pos[:, 2] > 0.5, 2.0, 0.0)
    stability = 0.5 / (1.0 + norm(robot_linvel))
    action = 0.1 * np.clip(1.0 - np.sum(np.abs(actions), axis=-1) / 12.0, 0.0, 1.0)
    return distance + height + stability + action, [distance, height, stability, action]


BATCHED = {
    "manipulator/ball_balancing": ball_balancing,
    "manipulator/ball_catching": ball_catching,
    "manipulator/ball_pushing": ball_pushing,
    "quadcopter/hovering": hovering,
    "quadcopter/velocity_tracking": quad_velocity,
    "quadcopter/wind_field": wind_field,
    "quadruped/running": running,
    "quadruped/velocity_tracking": quadruped_velocity,
    "quadruped/walking_to_target": walking,
}


def best_ns(f, repeats, calls):
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter_ns()
        for _ in range(calls):
            f()
        best = min(best, (time.perf_counter_ns() - t0) / calls)
    return best


def observations(fields, n, rng):
    obs = {}
    for name, dim, kind in fields:
        x = rng.normal(0.0, 1.0, size=(n, dim))
        if kind == "quat":
            x /= np.linalg.norm(x, axis=-1, keepdims=True)
        obs[name] = x
    return obs


def main():
    request = json.load(open(sys.argv[1]))
    rng = np.random.default_rng(7)
    out = {}
    for task in request["tasks"]:
        namespace = {}
        source = open(task["manual"]).read()
        exec(compile(source, task["manual"], "exec"), namespace)
        fn = namespace["reward_function"]
        params = fn.__code__.co_varnames[: fn.__code__.co_argcount]
        batched = BATCHED[task["id"]]
        rows = {}
        for n in request["ns"]:
            obs = observations(task["fields"], n, rng)
            per_env = [{p: obs[p][e].copy() for p in params} for e in range(n)]
            batch = {p: obs[p] for p in params}
            # agreement of the two Python forms (a check on the batched rewrite)
            want = np.array([float(fn(**kw)[0]) for kw in per_env])
            got = batched(**batch)[0]
            assert np.allclose(want, got, rtol=1e-12, atol=1e-12), task["id"]

            def cpython():
                for kw in per_env:
                    fn(**kw)

            def vectorised():
                batched(**batch)

            calls = max(1, 20000 // n)
            rows[str(n)] = {
                "cpython_ns": best_ns(cpython, 3, max(1, 2000 // n)) / n,
                "numpy_ns": best_ns(vectorised, 5, calls) / n,
            }
        out[task["id"]] = rows
    json.dump(out, open(sys.argv[2], "w"), indent=1)


if __name__ == "__main__":
    main()
