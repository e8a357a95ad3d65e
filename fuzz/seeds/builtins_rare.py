import math

import numpy as np


def reward_function(copter_pos, target_pos, copter_angvels, actions, copter_linvels):
    d = target_pos - copter_pos
    heading = np.arctan2(d[1], d[0])
    planar = np.hypot(d[0], d[1])
    spin = np.linalg.norm(copter_angvels, ord=1) + np.linalg.norm(copter_angvels, np.inf)
    rounded = np.round(copter_pos[2] * 10.0) / 10.0 + np.floor(d[2]) - np.ceil(d[2])
    logs = np.log1p(planar) + np.log(1.0 + np.exp(-planar)) + math.log10(1.0 + planar ** 2)
    trig = np.sin(heading) * np.cos(heading) + np.tan(0.1 * heading) + np.deg2rad(np.rad2deg(heading))
    signs = np.sign(d) * np.copysign(1.0, d) + np.fmod(d, 0.5) + np.reciprocal(1.0 + d * d)
    prod = np.prod(1.0 + 0.1 * np.tanh(actions)) + np.amax(actions) - np.amin(actions)
    flags = float(np.all(np.abs(actions) <= 1.0)) + float(np.any(np.isnan(copter_linvels)))
    flags += float(bool(np.isfinite(planar))) + len(actions) * 0.0
    vec = np.zeros(3) + np.ones(3) * 0.5 + np.array([1.0, 2.0, 3.0])
    p = pow(abs(planar), 1.5) + math.pow(abs(d[2]), 0.5) + np.power(2.0, -planar)
    mixed = max(planar, 0.1, d[2]) - min(spin, 5.0) + sum(vec) + sum([d[0], d[1]])
    return -planar + 0.1 * (logs + trig + np.sum(signs) + prod + flags + p + mixed + rounded)
