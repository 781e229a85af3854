"""The body beyond the drawing arm, on our rig: a head that looks at the chalk and a free arm that hangs
relaxed.  Both are secondary motion made from the tip's path as played, once a frame; pure numpy.

The head does not track the chalk frame by frame (a camera would; a person does not): its target holds
until the chalk leaves a small cone around it (a saccade's dead zone), then the head follows the new
target as a critically damped spring whose angular speed is capped.  So it lags by a fraction of a
second, never jitters on the staircase of a learned path, and holds still while the hand rests.  The
free arm is a damped pendulum from the shoulder, pushed by the trunk's small recoil as the drawing hand
accelerates, plus a slow breathing sway: a few degrees, never frozen.
"""

from __future__ import annotations

import numpy as np

HEAD_LAG = 0.12  # seconds: the spring's time constant (it settles in about twice that)
DEAD_ZONE = 4.0  # degrees: the chalk moves this far from the head's target before the head retargets
MAX_HEAD_SPEED = 120.0  # degrees a second, a calm head turn
GRAVITY = 9.81  # m/s²
ARM_PIVOT = 0.33  # metres from the shoulder to the free arm's centre of mass
ARM_DAMPING = 0.25  # of critical: a relaxed arm swings a little after a push
RECOIL = 0.06  # the trunk's acceleration as a share of the drawing hand's (the arm's mass over the body's)
BREATH_PERIOD = 4.0  # seconds
BREATH_SWAY = 1.0  # degrees either side
SWAY_LIMIT = 6.0  # degrees: the most the free arm swings either way
KEYS_PER_SECOND = 4.0  # of the head and the free arm: sparse, as an animator keys secondary motion


def aim_angles(points: np.ndarray, eye: np.ndarray) -> np.ndarray:
    """(yaw, pitch) degrees of the directions from ``eye`` to each of ``points`` (N, 3), thesis frame."""
    d = np.atleast_2d(np.asarray(points, dtype=float)) - np.asarray(eye, dtype=float)
    yaw = np.degrees(np.arctan2(d[:, 0], d[:, 2]))
    pitch = np.degrees(np.arctan2(d[:, 1], np.hypot(d[:, 0], d[:, 2])))
    return np.column_stack([yaw, pitch])


def aim_direction(angles: np.ndarray) -> np.ndarray:
    """Unit directions (N, 3) of (yaw, pitch) degrees (`aim_angles`' inverse)."""
    yaw, pitch = np.radians(np.atleast_2d(angles)).T
    return np.column_stack([np.sin(yaw) * np.cos(pitch), np.sin(pitch), np.cos(yaw) * np.cos(pitch)])


def head_aim(tips: np.ndarray, eye: np.ndarray, fps: float, lag: float = HEAD_LAG, dead_zone: float = DEAD_ZONE,
             max_speed: float = MAX_HEAD_SPEED) -> np.ndarray:
    """The head's (yaw, pitch) per frame, degrees (yaw about the thesis y axis from +z toward +x, pitch up
    from the xz plane), looking from ``eye`` at the chalk ``tips`` (F, 3) one a frame."""
    wanted = aim_angles(tips, eye)
    dt, omega = 1.0 / fps, 1.0 / lag
    aim = np.empty_like(wanted)
    target, position, velocity = wanted[0].copy(), wanted[0].copy(), np.zeros(2)
    for i, seen in enumerate(wanted):
        if np.linalg.norm(seen - target) > dead_zone:
            target = seen
        velocity = velocity + dt * (omega * omega * (target - position) - 2.0 * omega * velocity)
        speed = np.linalg.norm(velocity)
        if speed > max_speed:
            velocity *= max_speed / speed
        position = position + dt * velocity
        aim[i] = position
    return aim


def arm_sway(tips: np.ndarray, unit: float, fps: float, phase: float = 0.0) -> np.ndarray:
    """The free arm's (forward, sideways) swing per frame, degrees, as the drawing hand's ``tips`` (F, 3)
    thesis units (``unit`` metres each) push the trunk: a damped pendulum plus breathing."""
    count, dt = len(tips), 1.0 / fps
    hand = np.asarray(tips, dtype=float) * unit
    accel = np.zeros((count, 2))
    if count >= 3:
        inner = (hand[2:] - 2.0 * hand[1:-1] + hand[:-2]) / (dt * dt)
        accel[1:-1] = inner[:, [2, 0]]  # toward the board swings it forward, sideways sideways
    shoulder = -RECOIL * accel  # the trunk gives way opposite to the hand
    omega = np.sqrt(GRAVITY / ARM_PIVOT)
    # Semi-implicit Euler: stable while omega * dt < 2 (0.23 at 24 fps).
    swing, rate, out = np.zeros(2), np.zeros(2), np.empty((count, 2))
    for i in range(count):
        rate = rate + dt * (-omega * omega * swing - 2.0 * ARM_DAMPING * omega * rate - shoulder[i] / ARM_PIVOT)
        swing = swing + dt * rate
        out[i] = swing
    out = np.degrees(out)
    t = np.arange(count) * dt
    out[:, 0] += BREATH_SWAY * np.sin(2.0 * np.pi * t / BREATH_PERIOD + phase)
    out[:, 1] += 0.4 * BREATH_SWAY * np.sin(np.pi * t / BREATH_PERIOD + phase)
    return np.clip(out, -SWAY_LIMIT, SWAY_LIMIT)


def key_frames(count: int, fps: float) -> np.ndarray:
    """Which of ``count`` frames get a key: the first, one every `KEYS_PER_SECOND`th of a second, the last."""
    if count <= 0:
        return np.zeros(0, dtype=int)
    step = max(1, round(fps / KEYS_PER_SECOND))
    return np.unique(np.append(np.arange(0, count, step), count - 1))


def per_frame(times: np.ndarray, points: np.ndarray, first: int, last: int) -> np.ndarray:
    """``points`` (N, 3) reached at ``times`` (N,), sampled once a frame from ``first`` to ``last``,
    held before the first and after the last (between two figures the hand waits)."""
    frames = np.arange(first, last + 1, dtype=float)
    order = np.argsort(times, kind="stable")
    times, points = np.asarray(times, dtype=float)[order], np.asarray(points, dtype=float)[order]
    return np.column_stack([np.interp(frames, times, points[:, k]) for k in range(points.shape[1])])


__all__ = ["KEYS_PER_SECOND", "aim_angles", "aim_direction", "arm_sway", "head_aim", "key_frames", "per_frame"]
