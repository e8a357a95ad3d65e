"""The Isaac Gym quaternion and vector helpers, for the differential test.

rewardc has builtins with the meaning of the helpers of Isaac Gym's
torch_utils / IsaacGymEnvs' torch_jit_utils (quat_mul, quat_rotate, ...).
This module computes the same values with numpy, one operation at a time in
the order those helpers round, so that rewards calling them can be compared
with their compiled programs. Quaternions are (..., 4) arrays in the task's
component order (ORDER, set per case by ref.py: "xyzw" as in Isaac Gym, or
"wxyz"); vectors are (..., 3). Written for this test from the helpers'
documented formulas; no Isaac Gym code is used.
"""
import numpy as np
import torch  # the stand-in beside this file: results answer to torch's method names

ORDER = "xyzw"


def _parts(q):
    """x, y, z, w of quaternions in the task's order."""
    q = np.asarray(q, dtype=np.float64)
    if ORDER == "xyzw":
        return q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    return q[..., 1], q[..., 2], q[..., 3], q[..., 0]


def _quat(x, y, z, w):
    parts = (x, y, z, w) if ORDER == "xyzw" else (w, x, y, z)
    return np.stack(np.broadcast_arrays(*parts), axis=-1)


def _vec(v):
    v = np.asarray(v, dtype=np.float64)
    return v[..., 0], v[..., 1], v[..., 2]


def _cross(ax, ay, az, bx, by, bz):
    return ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx


def _sqrt_sum_squares(*cs):
    total = cs[0] * cs[0]
    for c in cs[1:]:
        total = total + c * c
    return np.sqrt(total)


def quat_mul(a, b):
    x1, y1, z1, w1 = _parts(a)
    x2, y2, z2, w2 = _parts(b)
    ww = (z1 + x1) * (x2 + y2)
    yy = (w1 - y1) * (w2 + z2)
    zz = (w1 + y1) * (w2 - z2)
    xx = ww + yy + zz
    qq = 0.5 * (xx + (z1 - x1) * (x2 - y2))
    w = qq - ww + (z1 - y1) * (y2 - z2)
    x = qq - xx + (x1 + w1) * (x2 + w2)
    y = qq - yy + (w1 - x1) * (y2 + z2)
    z = qq - zz + (z1 + y1) * (w2 - x2)
    return _quat(x, y, z, w)


def quat_conjugate(a):
    x, y, z, w = _parts(a)
    return _quat(-x, -y, -z, w)


def quat_apply(a, b):
    qx, qy, qz, qw = _parts(a)
    bx, by, bz = _vec(b)
    tx, ty, tz = _cross(qx, qy, qz, bx, by, bz)
    tx, ty, tz = tx * 2, ty * 2, tz * 2
    cx, cy, cz = _cross(qx, qy, qz, tx, ty, tz)
    return np.stack(np.broadcast_arrays(bx + qw * tx + cx, by + qw * ty + cy, bz + qw * tz + cz),
                    axis=-1)


def _rotate(q, v, sign):
    qx, qy, qz, qw = _parts(q)
    vx, vy, vz = _vec(v)
    s = 2.0 * (qw * qw) - 1.0
    cx, cy, cz = _cross(qx, qy, qz, vx, vy, vz)
    d = qx * vx + qy * vy + qz * vz
    out = []
    for v_k, c_k, q_k in ((vx, cx, qx), (vy, cy, qy), (vz, cz, qz)):
        a = v_k * s
        b = c_k * qw * 2.0
        c = q_k * d * 2.0
        out.append((a + b if sign > 0 else a - b) + c)
    return np.stack(np.broadcast_arrays(*out), axis=-1)


def quat_rotate(q, v):
    return _rotate(q, v, 1)


def quat_rotate_inverse(q, v):
    return _rotate(q, v, -1)


my_quat_rotate = quat_rotate
get_basis_vector = quat_rotate


def quat_axis(q, axis=0):
    basis = np.zeros(np.shape(q)[:-1] + (3,))
    basis[..., axis] = 1.0
    return quat_rotate(q, basis)


def normalize(x, eps=1e-9):
    x = np.asarray(x, dtype=np.float64)
    n = _sqrt_sum_squares(*[x[..., k] for k in range(x.shape[-1])])
    return x / np.maximum(n, eps)[..., None]


quat_unit = normalize


def tf_vector(q, v):
    return quat_apply(q, v)


def tf_apply(q, t, v):
    return quat_apply(q, v) + t


def tensor_clamp(t, min_t, max_t):
    return np.maximum(np.minimum(t, max_t), min_t)


saturate = tensor_clamp


def scale(x, lower, upper):
    return 0.5 * (x + 1.0) * (upper - lower) + lower


def unscale(x, lower, upper):
    return (2.0 * x - upper - lower) / (upper - lower)


def scale_transform(x, lower, upper):
    offset = (lower + upper) * 0.5
    return 2 * (x - offset) / (upper - lower)


def unscale_transform(x, lower, upper):
    offset = (lower + upper) * 0.5
    return x * (upper - lower) * 0.5 + offset


def normalize_angle(x):
    return np.arctan2(np.sin(x), np.cos(x))


def quat_from_angle_axis(angle, axis):
    theta = np.asarray(angle, dtype=np.float64) / 2
    ax = normalize(axis)
    s = np.sin(theta)
    q = _quat(ax[..., 0] * s, ax[..., 1] * s, ax[..., 2] * s, np.cos(theta))
    return normalize(q)


def quat_diff_rad(a, b):
    x, y, z, _ = _parts(quat_mul(a, quat_conjugate(b)))
    return 2.0 * np.arcsin(np.minimum(_sqrt_sum_squares(x, y, z), 1.0))


def copysign(a, b):
    return np.abs(a) * np.sign(b)


def get_euler_xyz(q):
    qx, qy, qz, qw = _parts(q)
    two_pi = 2 * np.pi
    sinr_cosp = 2.0 * (qw * qx + qy * qz)
    cosr_cosp = qw * qw - qx * qx - qy * qy + qz * qz
    roll = np.arctan2(sinr_cosp, cosr_cosp)
    sinp = 2.0 * (qw * qy - qz * qx)
    pitch = np.where(np.abs(sinp) >= 1, copysign(np.pi / 2.0, sinp), np.arcsin(np.clip(sinp, -1, 1)))
    siny_cosp = 2.0 * (qw * qz + qx * qy)
    cosy_cosp = qw * qw + qx * qx - qy * qy - qz * qz
    yaw = np.arctan2(siny_cosp, cosy_cosp)
    return np.mod(roll, two_pi), np.mod(pitch, two_pi), np.mod(yaw, two_pi)


def quat_from_euler_xyz(roll, pitch, yaw):
    cy, sy = np.cos(yaw * 0.5), np.sin(yaw * 0.5)
    cr, sr = np.cos(roll * 0.5), np.sin(roll * 0.5)
    cp, sp = np.cos(pitch * 0.5), np.sin(pitch * 0.5)
    qw = cy * cr * cp + sy * sr * sp
    qx = cy * sr * cp - sy * cr * sp
    qy = cy * cr * sp + sy * sr * cp
    qz = sy * cr * cp - cy * sr * sp
    return _quat(qx, qy, qz, qw)


def _wrapped(f):
    def g(*args, **kwargs):
        out = f(*args, **kwargs)
        if isinstance(out, tuple):
            return tuple(torch.as_tensor(o) for o in out)
        return torch.as_tensor(out)
    return g


NAMES = [
    "quat_mul", "quat_conjugate", "quat_apply", "quat_rotate", "quat_rotate_inverse", "my_quat_rotate",
    "get_basis_vector", "quat_axis", "normalize", "quat_unit", "tf_vector", "tf_apply", "tensor_clamp",
    "saturate", "scale", "unscale", "scale_transform", "unscale_transform", "normalize_angle",
    "quat_from_angle_axis", "quat_diff_rad", "copysign", "get_euler_xyz", "quat_from_euler_xyz",
]

# what a reward sees: every helper returns stand-in torch tensors
EXPORTS = {name: _wrapped(globals()[name]) for name in NAMES}
