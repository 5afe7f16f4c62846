"""Unit quaternions ``q = (w, x, y, z)`` (Hamilton, body-to-earth NED), batched ``(n_runs, 4)``.

The convention of PX4's ``matrix::Quaternion`` and ArduPilot's ``Quaternion``: ``q`` rotates a
body-frame vector into the earth frame, ``v_E = q v_B q^*``; Euler angles are 3-2-1.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "cross3",
    "quat_axis_angle",
    "quat_canonical",
    "quat_conj",
    "quat_from_axis_angle",
    "quat_from_euler",
    "quat_from_two_vectors",
    "quat_mul",
    "quat_rotate",
]


def quat_from_euler(phi, theta, psi) -> np.ndarray:
    """``q`` of 3-2-1 Euler angles (rad), shape (n_runs, 4)."""
    cr, sr = np.cos(phi / 2), np.sin(phi / 2)
    cp, sp = np.cos(theta / 2), np.sin(theta / 2)
    cy, sy = np.cos(psi / 2), np.sin(psi / 2)
    return np.stack(
        [
            cr * cp * cy + sr * sp * sy,
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
        ],
        axis=-1,
    )


def quat_mul(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Hamilton product ``p q``."""
    pw, px, py, pz = p[..., 0], p[..., 1], p[..., 2], p[..., 3]
    qw, qx, qy, qz = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    return np.stack(
        [
            pw * qw - px * qx - py * qy - pz * qz,
            pw * qx + px * qw + py * qz - pz * qy,
            pw * qy - px * qz + py * qw + pz * qx,
            pw * qz + px * qy - py * qx + pz * qw,
        ],
        axis=-1,
    )


def quat_conj(q: np.ndarray) -> np.ndarray:
    """Conjugate (the inverse of a unit quaternion)."""
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def quat_canonical(q: np.ndarray) -> np.ndarray:
    """``q`` or ``-q``, whichever has ``w >= 0`` (the antipodal ambiguity)."""
    return np.where(q[..., :1] < 0, -q, q)


def cross3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a x b`` over the last axis (3-vectors, batched)."""
    # np.cross costs ~20 us of dispatch per call on small batches; this is the same arithmetic
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def quat_rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``q v q^*`` for vectors ``v`` (n_runs, 3)."""
    w, u = q[..., :1], q[..., 1:]
    t = 2.0 * cross3(u, v)
    return v + w * t + cross3(u, t)


def quat_from_two_vectors(src: np.ndarray, dst: np.ndarray) -> np.ndarray:
    """The shortest rotation taking unit vector ``src`` to unit ``dst`` (PX4's
    ``Quaternion(src, dst)``; the antiparallel case picks an axis orthogonal to ``src``)."""
    cr = cross3(src, dst)
    dt = np.sum(src * dst, axis=-1, keepdims=True)
    q = np.concatenate([dt + np.sqrt(dt * dt + np.sum(cr * cr, axis=-1, keepdims=True)), cr], -1)
    anti = (np.linalg.norm(cr, axis=-1) < 1e-5) & (dt[..., 0] < 0)
    if np.any(anti):  # 180 deg: rotate about an axis orthogonal to src
        ax = np.where(
            (np.abs(src[..., 0]) < np.abs(src[..., 2]))[..., None],
            np.stack([np.zeros_like(src[..., 0]), -src[..., 2], src[..., 1]], -1),
            np.stack([src[..., 1], -src[..., 0], np.zeros_like(src[..., 0])], -1),
        )
        q = np.where(anti[..., None], np.concatenate([np.zeros_like(dt), ax], -1), q)
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def quat_from_axis_angle(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Rotation by ``angle`` (rad, (n_runs,)) about the unit ``axis`` (n_runs, 3)."""
    h = angle[..., None] / 2
    return np.concatenate([np.cos(h), np.sin(h) * axis], -1)


def quat_axis_angle(q: np.ndarray) -> np.ndarray:
    """Rotation vector ``axis * angle`` (rad) of ``q``, angle wrapped into [-pi, pi]."""
    u = q[..., 1:]
    s = np.linalg.norm(u, axis=-1)
    ang = 2.0 * np.arctan2(s, q[..., 0])
    ang = np.where(ang > np.pi, ang - 2 * np.pi, ang)
    scale = np.where(s > 1e-12, ang / np.where(s > 1e-12, s, 1.0), 2.0)
    return u * scale[..., None]
