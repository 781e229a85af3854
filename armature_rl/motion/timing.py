"""Human timing of a learned path: when the tip reaches each pose, the path itself unchanged.

Three regularities of human hand movement set the times:

- pen down, the two-thirds power law (Lacquaniti, Terzuolo and Viviani
  1983): the tip's speed along the path is k * curvature ** (-1/3), slow in
  tight curves, fast on straight runs;
- pen up (and a reach), a minimum-jerk move (Flash and Hogan 1985) over the
  move's whole path: it starts and ends at rest, with a bell-shaped speed;
- a short dwell at a corner sharper than `CORNER_DEGREES` and at each landing
  of the pen.

The learned poses move one joint one grid step at a time, so the tip's path
zigzags around the figure at the grid's scale (on `fine`'s 1 degree grid the
raw path of the circle is 1.76 times the circle's length).  Speed and
curvature are therefore those of the path smoothed over a few units
(`smoothed_path`): the zigzag is not the figure's curvature, and the eye
follows the smoothed progress, not each grid step.  The durations are today's:
a pen-down run or a pen-up move takes its raw length over the hand speed, as
the constant-speed timing gives it, so ``speed`` keeps its meaning; only the
dwells add time.

Pure numpy, used by the bake (scene/timeline.py) and by the benchmark, which
measures what Blender plays with `power_law_fit` and `minimum_jerk_r2`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..common.errors import ArmatureRLError

# numpy 2 names it trapezoid (trapz is gone from 2.4); numpy 1.26, Blender's, has only trapz.
_trapezoid = getattr(np, "trapezoid", None) or np.trapz

SMOOTHING = 3.0  # thesis units of raw path: the Gaussian's sigma that removes the grid's zigzag
SPACING = 0.25  # thesis units: the raw path's resampling step
EXPONENT = -1.0 / 3.0  # the power law's: v = k * curvature ** EXPONENT
SPEED_CAP = 2.2  # the fastest pen-down speed, over the run's mean (straight runs: the law's v is unbounded)
EASE = 1.0  # thesis units of smoothed path over which a stroke speeds up from rest and slows to its end
EASE_FLOOR = 0.5  # the share of the law's speed a stroke starts and ends at
CORNER_DEGREES = 60.0  # a turn sharper than this, within `CORNER_SPAN` on each side, is a corner
CORNER_SPAN = 5.0  # thesis units of smoothed path (an arc of radius 10 turns 57 degrees over two spans)
CORNER_DWELL = 0.06  # seconds the hand rests at a corner
LANDING_DWELL = 0.10  # seconds the chalk rests where it lands
PEN_UP_PEAK = 2.5  # a pen-up move's peak speed at most this times the writing's mean (it slows down if need be)
MINIMUM_JERK_PEAK = 1.875  # a minimum-jerk move's peak speed over its mean
LEAST_MOVE = 0.02  # frames: the shortest a move takes; Blender merges keys 0.01 frames apart (FCurve.update)


@dataclass(frozen=True)
class HumanTiming:
    """The human timing's settings (the module's constants unless a caller chooses otherwise)."""

    smoothing: float = SMOOTHING
    speed_cap: float = SPEED_CAP
    ease: float = EASE
    corner_degrees: float = CORNER_DEGREES
    corner_dwell: float = CORNER_DWELL
    landing_dwell: float = LANDING_DWELL


def _gaussian_smooth(values: np.ndarray, sigma_samples: float) -> np.ndarray:
    """Each row the Gaussian-weighted mean of its neighbours; near the ends the kernel is cut and
    renormalised (the path's ends stay near its ends instead of being pulled to a mirror image)."""
    if sigma_samples <= 0 or len(values) < 3:
        return values.copy()
    half = int(np.ceil(3 * sigma_samples))
    offsets = np.arange(-half, half + 1)
    kernel = np.exp(-0.5 * (offsets / sigma_samples) ** 2)
    count = len(values)
    out = np.zeros_like(values, dtype=float)
    weight = np.zeros(count)
    for offset, w in zip(offsets, kernel):
        lo, hi = max(0, -offset), min(count, count - offset)
        if hi <= lo:  # a kernel wider than the path: this neighbour is past its end
            continue
        out[lo:hi] += w * values[lo + offset:hi + offset]
        weight[lo:hi] += w
    return out / weight[:, None] if values.ndim == 2 else out / weight


@dataclass(frozen=True)
class SmoothPath:
    """A polyline resampled every `SPACING` of raw arc length and smoothed: ``raw`` (m,) the raw arc
    length of each sample, ``points`` (m, 3) the smoothed points, ``progress`` (m,) the smoothed arc
    length, ``curvature`` (m,) the smoothed path's curvature (1 / units)."""

    raw: np.ndarray
    points: np.ndarray
    progress: np.ndarray
    curvature: np.ndarray

    def at(self, raw_length: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(progress, curvature) at raw arc lengths along the path."""
        return (np.interp(raw_length, self.raw, self.progress), np.interp(raw_length, self.raw, self.curvature))


def arc_length(points: np.ndarray) -> np.ndarray:
    """Cumulative length along a polyline (m, 3), from 0."""
    points = np.asarray(points, dtype=float)
    return np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))])


def smoothed_path(points: np.ndarray, smoothing: float = SMOOTHING, spacing: float = SPACING) -> SmoothPath:
    """The path through ``points`` (m, 3) smoothed over ``smoothing`` units of its own length.

    Curvature is the turn of the smoothed tangent per unit of smoothed length;
    where the path does not advance (a single point) it is 0.
    """
    points = np.asarray(points, dtype=float)
    raw = arc_length(points)
    total = raw[-1]
    if total <= 1e-9:
        zeros = np.zeros(1)
        return SmoothPath(zeros, points[:1].copy(), zeros, zeros.copy())
    grid = np.linspace(0.0, total, max(int(np.ceil(total / spacing)), 2) + 1)
    resampled = np.column_stack([np.interp(grid, raw, points[:, k]) for k in range(points.shape[1])])
    smooth = _gaussian_smooth(resampled, smoothing / (grid[1] - grid[0]))
    steps = np.linalg.norm(np.diff(smooth, axis=0), axis=1)
    progress = np.concatenate([[0.0], np.cumsum(steps)])
    return SmoothPath(grid, smooth, progress, _curvature(smooth, progress))


def _curvature(points: np.ndarray, progress: np.ndarray) -> np.ndarray:
    """|d tangent / ds| of a densely sampled smooth curve, by central differences in its arc length."""
    if len(points) < 3:
        return np.zeros(len(points))
    ds = np.maximum(np.gradient(progress), 1e-12)
    tangent = np.gradient(points, axis=0) / ds[:, None]
    norms = np.linalg.norm(tangent, axis=1)
    tangent = tangent / np.maximum(norms, 1e-12)[:, None]
    turn = np.gradient(tangent, axis=0) / ds[:, None]
    return np.linalg.norm(turn, axis=1)


def power_law_speed(curvature: np.ndarray, cap: float = SPEED_CAP) -> np.ndarray:
    """Relative speeds curvature ** (-1/3), capped at ``cap`` times their mean over the path's time.

    The mean over time of a speed v along a path of length L is L / T with
    T = integral of ds / v; capping changes that mean, so the cap is found by a
    few fixed-point rounds (it converges in two or three here).
    """
    speed = np.maximum(curvature, 1e-9) ** EXPONENT
    for _round in range(8):
        mean = len(speed) / np.sum(1.0 / speed)  # equal steps of length: the time-mean speed
        capped = np.minimum(speed, cap * mean)
        if np.allclose(capped, speed):
            break
        speed = capped
    return speed


def minimum_jerk_progress(tau: np.ndarray) -> np.ndarray:
    """The share of its length a minimum-jerk move has covered at the share ``tau`` of its time."""
    tau = np.clip(tau, 0.0, 1.0)
    return tau ** 3 * (10 - 15 * tau + 6 * tau ** 2)


def minimum_jerk_speed(tau: np.ndarray) -> np.ndarray:
    """A minimum-jerk move's speed over its mean, at the share ``tau`` of its time (peak 1.875)."""
    tau = np.clip(tau, 0.0, 1.0)
    return 30 * tau ** 2 * (1 - tau) ** 2


def _ease(progress: np.ndarray, length: float, ease: float) -> np.ndarray:
    """A speed factor from `EASE_FLOOR` at each end of a stroke to 1 within ``ease`` units (smoothstep)."""
    if ease <= 0:
        return np.ones_like(progress)
    near = np.minimum(progress, length - progress) / ease
    x = np.clip(near, 0.0, 1.0)
    return EASE_FLOOR + (1 - EASE_FLOOR) * x * x * (3 - 2 * x)


def _run_times(hands: np.ndarray, duration: float, pen_down: bool, settings: HumanTiming) -> np.ndarray:
    """Times (from 0 to ``duration``) at which the tip reaches each of ``hands`` in one run."""
    path = smoothed_path(hands, settings.smoothing)
    raw = arc_length(hands)
    if path.raw[-1] <= 1e-9 or len(hands) < 2:
        return np.linspace(0.0, duration, len(hands))
    if pen_down:
        speed = power_law_speed(path.curvature, settings.speed_cap)
        speed = speed * _ease(path.progress, path.progress[-1], settings.ease)
        cells = np.diff(path.progress) / (0.5 * (speed[1:] + speed[:-1]))
        elapsed = np.concatenate([[0.0], np.cumsum(cells)])
        elapsed *= duration / elapsed[-1]
        return np.interp(raw, path.raw, elapsed)
    # Minimum jerk over the smoothed progress: invert progress(tau) on a fine table.
    tau = np.linspace(0.0, 1.0, 2001)
    share = np.interp(raw, path.raw, path.progress) / path.progress[-1]
    return duration * np.interp(share, minimum_jerk_progress(tau), tau)


def corners(hands: np.ndarray, degrees: float = CORNER_DEGREES, span: float = CORNER_SPAN,
            smoothing: float = SMOOTHING) -> list[int]:
    """Indices of ``hands`` (one pen-down run) where the path turns by more than ``degrees``
    within ``span`` units of smoothed path on each side: the sharpest pose of each such turn."""
    path = smoothed_path(hands, smoothing)
    if path.progress[-1] < 2 * span:
        return []
    s = path.progress
    before = np.interp(s - span, s, np.arange(len(s)))
    after = np.interp(s + span, s, np.arange(len(s)))
    inside = (s - span >= 0) & (s + span <= s[-1])
    pts = path.points

    def at(index):
        return np.column_stack([np.interp(index, np.arange(len(s)), pts[:, k]) for k in range(pts.shape[1])])

    incoming = pts - at(before)
    outgoing = at(after) - pts
    cos = np.sum(incoming * outgoing, axis=1) / np.maximum(
        np.linalg.norm(incoming, axis=1) * np.linalg.norm(outgoing, axis=1), 1e-12)
    turn = np.degrees(np.arccos(np.clip(cos, -1, 1)))
    turn[~inside] = 0.0
    found, sharp = [], turn > degrees
    raw = arc_length(hands)
    for begin, end in _runs(sharp):
        peak = begin + int(np.argmax(turn[begin:end + 1]))
        found.append(int(np.argmin(np.abs(raw - path.raw[peak]))))
    return sorted(set(found))


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    edges = np.diff(np.concatenate([[0], np.asarray(mask, dtype=np.int8), [0]]))
    return list(zip(np.flatnonzero(edges == 1).tolist(), (np.flatnonzero(edges == -1) - 1).tolist()))


@dataclass(frozen=True)
class Timed:
    """A path's human timing: ``frames`` (n,) when the tip reaches each pose (the first at 0),
    ``holds`` (n,) how many frames it rests there before moving on, and the pose indices of
    the corners and landings that rest."""

    frames: np.ndarray
    holds: np.ndarray
    corners: tuple
    landings: tuple


def human_frames(hands: np.ndarray, pen: np.ndarray | None, speed: float, fps: float,
                 settings: HumanTiming = HumanTiming(), reach: bool = False) -> Timed:
    """The human timing of a path of tip positions ``hands`` (n, 3) in thesis units.

    ``pen`` is one flag per pose (a written text) or None (a figure: pen down
    throughout); ``reach`` makes the whole path one pen-up move.  A move is
    pen down when both its poses are.  Each run of pen-down moves is timed by
    the power law, each run of pen-up moves as one minimum-jerk move; each
    run takes its raw length over ``speed`` (units per second), the time the
    constant-speed timing gives it.
    """
    hands = np.asarray(hands, dtype=float)
    count = len(hands)
    if count == 0:
        raise ArmatureRLError("a path needs at least one pose")
    if speed <= 0 or fps <= 0:
        raise ArmatureRLError(f"speed and fps must be positive, got {speed} and {fps}")
    flags = np.ones(count, dtype=bool) if pen is None else np.asarray(pen, dtype=bool)
    if len(flags) != count:
        raise ArmatureRLError(f"the pen has {len(flags)} flags for {count} poses")
    if reach:
        flags = np.zeros(count, dtype=bool)
    down = flags[:-1] & flags[1:]  # per move
    frames = np.zeros(count)
    holds = np.zeros(count)
    corner_poses, landing_poses = [], []
    runs = _move_runs(down)
    # The writing's mean speed along its smoothed path: a pen-up move whose smoothed path is much
    # straighter than the writing's zigzag would otherwise peak far above it.
    written = [(smoothed_path(hands[b:e + 2], settings.smoothing).progress[-1], arc_length(hands[b:e + 2])[-1])
               for b, e, is_down in runs if is_down]
    writing_mean = sum(s for s, _ in written) / max(sum(r for _, r in written), 1e-12) * speed / fps
    # Moves grouped into runs of one pen state; a run spans poses begin..end+1.
    for begin, end, is_down in runs:
        segment = hands[begin:end + 2]
        length = arc_length(segment)[-1]
        duration = length / speed * fps
        if not is_down and written:
            smooth_length = smoothed_path(segment, settings.smoothing).progress[-1]
            duration = max(duration, MINIMUM_JERK_PEAK * smooth_length / (PEN_UP_PEAK * writing_mean))
        times = _run_times(segment, duration, is_down, settings)
        if is_down:
            if begin > 0 and settings.landing_dwell > 0:
                landing_poses.append(begin)
            corner_poses.extend(begin + k for k in corners(segment, settings.corner_degrees, smoothing=settings.smoothing)
                                if 0 < k < len(segment) - 1)
        moves = np.maximum(np.diff(times), LEAST_MOVE)
        frames[begin + 1:end + 2] = moves  # filled with move times, summed below
    for pose in landing_poses:
        holds[pose] = settings.landing_dwell * fps
    for pose in corner_poses:
        holds[pose] = max(holds[pose], settings.corner_dwell * fps)
    moves = frames[1:].copy()
    frames = np.concatenate([[0.0], np.cumsum(moves + holds[:-1])])
    return Timed(frames, holds, tuple(sorted(set(corner_poses))), tuple(landing_poses))


def _move_runs(down: np.ndarray) -> list[tuple[int, int, bool]]:
    """(first move, last move, pen down) of each run of moves with one pen state."""
    runs = []
    start = 0
    for k in range(1, len(down) + 1):
        if k == len(down) or down[k] != down[start]:
            runs.append((start, k - 1, bool(down[start])))
            start = k
    return runs


# --- Measurement: what Blender plays, against the laws ------------------------------------------

@dataclass(frozen=True)
class PowerLawFit:
    """log speed = exponent * log curvature + c, fitted by least squares: the exponent, its R²,
    the samples used and the samples left out (straight runs, where the law has no finite speed)."""

    exponent: float
    r2: float
    samples: int
    left_out: int


RESTING = 0.05  # a sample slower than this share of the median speed is the hand at rest (a dwell)


def power_law_fit(speed: np.ndarray, curvature: np.ndarray, steady: np.ndarray | None = None,
                  least_curvature: float = 0.0) -> PowerLawFit:
    """The fit of log ``speed`` on log ``curvature`` over the ``steady`` samples (a dwell is a rest,
    whose log speed is minus infinity, not a point of the law) with curvature of at least
    ``least_curvature``."""
    speed, curvature = np.asarray(speed, dtype=float), np.asarray(curvature, dtype=float)
    used = (curvature >= max(least_curvature, 1e-12)) & (speed > 0)
    if steady is not None:
        used &= np.asarray(steady, dtype=bool)
    if used.sum() < 3:
        return PowerLawFit(float("nan"), float("nan"), int(used.sum()), int((~used).sum()))
    x, y = np.log(curvature[used]), np.log(speed[used])
    slope, intercept = np.polyfit(x, y, 1)
    residual = y - (slope * x + intercept)
    spread = np.sum((y - y.mean()) ** 2)
    r2 = 1.0 - np.sum(residual ** 2) / spread if spread > 0 else float("nan")
    return PowerLawFit(float(slope), float(r2), int(used.sum()), int((~used).sum()))


def minimum_jerk_r2(times: np.ndarray, speed: np.ndarray) -> float:
    """R² of a move's speed profile (``times`` from its start to its end) against the minimum-jerk
    profile of the same length and duration."""
    times, speed = np.asarray(times, dtype=float), np.asarray(speed, dtype=float)
    duration = times[-1] - times[0]
    if duration <= 0 or len(times) < 3:
        return float("nan")
    mean = _trapezoid(speed, times) / duration
    model = mean * minimum_jerk_speed((times - times[0]) / duration)
    spread = np.sum((speed - speed.mean()) ** 2)
    return float(1.0 - np.sum((speed - model) ** 2) / spread) if spread > 0 else float("nan")


def sampled_motion(times: np.ndarray, hands: np.ndarray, smoothing: float = SMOOTHING,
                   window: float = 1.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(speed, curvature, steady) of the tip sampled at ``times`` (frames; dense, several per frame)
    as a viewer sees it: the speed of its progress along the smoothed path from a frame to the next
    (``window`` frames, units per frame), that path's curvature at each sample, and whether the
    sample's window is free of a rest (a dwell), where the speed is an average of moving and resting."""
    times, hands = np.asarray(times, dtype=float), np.asarray(hands, dtype=float)
    path = smoothed_path(hands, smoothing)
    progress, curvature = path.at(arc_length(hands))
    half = 0.5 * window
    late, early = np.minimum(times + half, times[-1]), np.maximum(times - half, times[0])
    ahead, behind = np.interp(late, times, progress), np.interp(early, times, progress)
    speed = (ahead - behind) / np.maximum(late - early, 1e-12)
    step = np.diff(progress) / np.maximum(np.diff(times), 1e-12)
    moving = step > RESTING * np.median(step) if len(step) else np.zeros(0, dtype=bool)
    resting = np.concatenate([[False], ~moving]) | np.concatenate([~moving, [False]])
    rest_times = times[resting]
    if len(rest_times):
        nearest = np.searchsorted(rest_times, times)
        gap = np.minimum(np.abs(times - rest_times[np.clip(nearest, 0, len(rest_times) - 1)]),
                         np.abs(times - rest_times[np.clip(nearest - 1, 0, len(rest_times) - 1)]))
        steady = gap > half
    else:
        steady = np.ones(len(times), dtype=bool)
    return speed, curvature, steady
