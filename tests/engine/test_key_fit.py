"""armature_rl/motion/key_fit.py: fewer keys on a grid staircase, judged by the tip."""

import numpy as np
import pytest

from armature_rl.motion import key_fit
from armature_rl.drawing.chalk import interpolated_poses


def staircase(count: int = 400) -> tuple[np.ndarray, np.ndarray]:
    """A diagonal walked on a 1 unit grid, one joint a step (x, x, y, x, x, y, ...): times and poses."""
    poses = [np.zeros(3)]
    for k in range(count):
        step = np.zeros(3)
        step[1 if k % 3 == 2 else 0] = 1.0
        poses.append(poses[-1] + step)
    return np.arange(count + 1, dtype=float) * 0.3, np.array(poses)


def identity(poses: np.ndarray) -> np.ndarray:
    return np.atleast_2d(np.asarray(poses, dtype=float))


def played(times, poses, masks, at):
    return key_fit.linear_play(times, poses, at)(masks)


def distance_to_polyline(points, line):
    start, end = line[:-1], line[1:]
    along = end - start
    share = np.clip(np.einsum("mij,ij->mi", points[:, None] - start, along) / np.sum(along * along, axis=1), 0, 1)
    nearest = start + share[..., None] * along
    return np.linalg.norm(points[:, None] - nearest, axis=2).min(axis=1)


def test_a_staircase_keeps_far_fewer_keys_and_the_tip_stays_within_the_tolerance():
    times, poses = staircase()
    # The steps' corners are 0.89 off the diagonal, which passes within 0.5 of the steps themselves
    # (and each joint's curve within 0.67 of its line).
    masks = key_fit.fit_keys(times, poses, identity, tolerance=0.75, timing_tolerance=0.75)
    assert masks.shape == poses.shape and masks[[0, -1]].all()
    assert masks[:, :2].sum(axis=0).max() < 0.1 * len(times)  # a straight line through the steps
    at = key_fit.test_times(times)
    path = interpolated_poses(poses, 2)
    assert distance_to_polyline(played(times, poses, masks, at), path).max() <= 0.75 + 1e-6
    # Without the tolerance every key stays, and 0.05 keeps more than 0.5.
    assert key_fit.fit_keys(times, poses, identity, tolerance=0.0).all()
    tight = key_fit.fit_keys(times, poses, identity, tolerance=0.25)
    assert tight.sum() > masks.sum()


def test_the_timing_along_the_path_is_kept_within_its_tolerance():
    times, poses = staircase(300)
    times = times ** 1.5 / times[-1] ** 0.5  # the hand speeds up along the path
    masks = key_fit.fit_keys(times, poses, identity, tolerance=0.5, timing_tolerance=0.1)
    at = key_fit.test_times(times)
    tips = played(times, poses, masks, at)
    learned = played(times, poses, np.ones_like(masks), at)
    direction = np.array([2.0, 1.0, 0.0]) / np.sqrt(5.0)
    assert np.abs((tips - learned) @ direction).max() <= 0.1 + 1e-6
    loose = key_fit.fit_keys(times, poses, identity, tolerance=0.5, timing_tolerance=0.5)
    assert loose.sum() < masks.sum()


def test_kept_keys_and_the_contact_band_hold():
    times, poses = staircase(200)
    poses[:, 2] = np.where(np.arange(len(poses)) < 100, 0.0, 3.0)  # touching the board at z = 0, then lifted
    keep = [37, 38]
    masks = key_fit.fit_keys(times, poses, identity, keep=keep, tolerance=2.0, board=(0.0, 1.0),
                             timing_tolerance=2.0)
    assert masks[keep].all()
    at = key_fit.test_times(times)
    tips = played(times, poses, masks, at)
    learned = played(times, poses, np.ones_like(masks), at)
    np.testing.assert_array_equal(np.abs(tips[:, 2]) <= 1.0, np.abs(learned[:, 2]) <= 1.0)


def test_a_player_other_than_linear_is_what_is_judged():
    """A caller's own playback (Blender's Bezier) decides: one that lags the keys by a unit gets more keys."""
    times, poses = staircase(150)

    def lagging(masks):
        values = played(times, poses, masks, key_fit.test_times(times))
        return values - np.array([0.6, 0.0, 0.0])

    masks = key_fit.fit_keys(times, poses, identity, tolerance=0.6, timing_tolerance=0.6, play=lagging)
    assert masks.sum() > 2 * key_fit.fit_keys(times, poses, identity, tolerance=0.6, timing_tolerance=0.6).sum()


def wandering_walk(rng, steps: int = 600) -> np.ndarray:
    """A 1 degree grid walk of the arm's four joints, one joint a step (`fine`'s staircase), turning every 60."""
    pose, walk = np.array([0.0, 20.0, 0.0, 60.0]), []
    for k in range(steps + 1):
        walk.append(pose.copy())
        if k % 60 == 0:
            directions, weights = rng.choice([-1.0, 1.0], 4), rng.random(4)
        joint = rng.choice(4, p=weights / weights.sum())
        pose[joint] += directions[joint]
    return np.array(walk)


@pytest.mark.parametrize("tolerance", [0.5, 1.0, 2.5])
def test_judging_again_only_where_a_new_key_changes_the_play_keeps_the_keys_of_judging_everywhere(arm4, tolerance,
                                                                                                   monkeypatch):
    """On LINEAR curves each round judges again only the test times between a new key's neighbours: the
    masks of judging every test time every round (the same LINEAR play passed as the caller's own), on
    the arm's 1 degree staircases, with and without the board."""
    judged_again = []
    changed_samples = key_fit._changed_samples
    monkeypatch.setattr(key_fit, "_changed_samples", lambda *a: judged_again.append(changed_samples(*a)) or judged_again[-1])
    rng = np.random.default_rng(4)
    for _ in range(3):
        poses = wandering_walk(rng)
        times = np.arange(len(poses)) * 0.05
        for board in (None, (arm4.board_z, 3.0)):
            full = key_fit.linear_play(times, poses, key_fit.test_times(times))  # taken as a caller's: all judged
            masks = key_fit.fit_keys(times, poses, arm4.forward_kinematics, tolerance=tolerance, board=board)
            again = key_fit.fit_keys(times, poses, arm4.forward_kinematics, tolerance=tolerance, board=board, play=full)
            np.testing.assert_array_equal(masks, again)
    # Rounds judged again, most late ones on a small part of the 1,201 test times: what is compared above.
    assert len(judged_again) >= 10 and sum(len(c) < 300 for c in judged_again) >= 5


@pytest.mark.parametrize("count", [1, 2])
def test_short_paths_keep_their_keys(count):
    times, poses = np.arange(count, dtype=float), np.zeros((count, 3))
    assert key_fit.fit_keys(times, poses, identity).all()
    assert key_fit.keys_per_second(np.ones((4, 2), dtype=bool), 2.0) == 2.0


def test_chalk_times_hold_every_key_and_are_the_same_places_whatever_the_timing():
    even = np.arange(5, dtype=float)
    uneven = np.array([0.0, 0.5, 2.5, 3.0, 7.0])
    for times in (even, uneven):
        at = key_fit.chalk_times(times, 4)
        assert len(at) == 4 * (len(times) - 1) + 1 and set(times) <= set(at.tolist())
        share = np.interp(at, times, np.arange(len(times), dtype=float))  # in moves, not frames
        np.testing.assert_allclose(share, np.arange(len(at)) / 4)


def test_the_chalk_keeps_its_metrics_when_the_fit_cuts_a_corner():
    """A staircase along y = 0 with one tooth out to y = 2: a fit within 2.5 units cuts the tooth off,
    and the chalk then lies nearer the figure than the learned chalk did. keep_chalk puts the tooth's
    keys back, so the chalk's worst distance to the figure is the learned one again."""
    times, poses = staircase(120)
    poses[:, 1] = 0.0
    poses[60, 1] = 2.0  # the tooth, one pose: its moves are 59 to 60 and 60 to 61
    ideal = [np.array([[0.0, 0.0], [poses[-1, 0], 0.0]])]
    board = (0.0, 1.0)
    fitted = key_fit.fit_keys(times, poses, identity, tolerance=2.5, timing_tolerance=2.5)
    at = key_fit.chalk_times(times)
    learned = key_fit.chalk_metrics(played(times, poses, np.ones_like(fitted), at), np.ones(len(at), bool),
                                    ideal, board)
    cut = key_fit.chalk_metrics(played(times, poses, fitted, at), np.ones(len(at), bool), ideal, board)
    assert learned[0] == pytest.approx(2.0) and cut[0] < 1.5
    kept = key_fit.keep_chalk(times, poses, fitted, identity, ideal, board)
    assert kept[[59, 60, 61]].all() and kept.sum() < 0.5 * kept.size
    # Only the keys of the tooth's two moves come back (where the learned chalk was worst), none elsewhere.
    assert set(np.flatnonzero((kept & ~fitted).any(axis=1)).tolist()) <= {59, 60, 61}
    again = key_fit.chalk_metrics(played(times, poses, kept, at), np.ones(len(at), bool), ideal, board)
    assert abs(again[0] - learned[0]) <= key_fit.CHALK_SLACK and abs(again[2] - learned[2]) <= key_fit.CHALK_SLACK


def test_a_larger_tolerance_keeps_fewer_keys_and_the_timing_within_half_of_it():
    """The along-path bound is half the tolerance, not a fixed 0.25 that bound every tolerance above 0.5
    (--key-tolerance 2 and 10 kept as many keys as 0.5 on our arm, or more: issue 36, 6)."""
    times, poses = staircase(300)
    times = times ** 1.5 / times[-1] ** 0.5  # the hand speeds up along the path: the timing binds
    counts = [key_fit.fit_keys(times, poses, identity, tolerance=t).sum() for t in (0.5, 1.0, 2.0, 4.0)]
    assert counts == sorted(counts, reverse=True) and counts[-1] < 0.5 * counts[0], counts
    at = key_fit.test_times(times)
    learned = played(times, poses, np.ones_like(poses, dtype=bool), at)
    direction = np.array([2.0, 1.0, 0.0]) / np.sqrt(5.0)
    for tolerance in (0.5, 2.0):
        masks = key_fit.fit_keys(times, poses, identity, tolerance=tolerance)
        along = np.abs((played(times, poses, masks, at) - learned) @ direction).max()
        assert along <= key_fit.TIMING_SHARE * tolerance + 1e-6
    assert key_fit.TIMING_SHARE * key_fit.TOLERANCE == key_fit.TIMING_TOLERANCE == 0.25  # the default's, as before


def test_a_joint_that_does_not_move_keeps_only_its_ends():
    """Joint 0 spikes at two neighbouring moves, the others hold still: every spike is kept on joint 0
    (its first pass, before any tip check), and nothing needs a key on the joints at rest."""
    times = np.arange(5, dtype=float)
    poses = np.zeros((5, 3))
    poses[:, 0] = [0.0, 4.0, 0.0, 6.0, 0.0]
    masks = key_fit.fit_keys(times, poses, identity, tolerance=0.5, timing_tolerance=0.5)
    assert masks[:, 0].all() and masks[:, 1:].sum() == 4


def test_each_joints_first_pass_allows_the_tolerance_over_its_lever():
    """A joint whose degree moves the tip 10 units (a long lever) walks in 0.1 degree steps: its curve keeps
    the keys the tip needs (the tolerance over 10 degrees, not over 1), so the joints at rest never
    need a key put back by the tip's check."""
    rng = np.random.default_rng(3)
    poses = np.zeros((200, 3))
    poses[:, 0] = np.cumsum(rng.choice([0.0, 0.1], 200)) * np.where(np.arange(200) < 100, 1, -1)

    def long_lever(values):
        return identity(values) * [10.0, 1.0, 1.0]

    times = np.arange(200, dtype=float)
    masks = key_fit.fit_keys(times, poses, long_lever, tolerance=0.5, timing_tolerance=0.5)
    assert masks[:, 1:].sum() == 4 and 2 < masks[:, 0].sum() < 200
    tips = long_lever(played(times, poses, masks, key_fit.test_times(times)))
    learned = long_lever(played(times, poses, np.ones_like(masks), key_fit.test_times(times)))
    assert np.abs(tips - learned).max() <= 0.5 + 1e-9


def test_the_tip_is_judged_halfway_between_keys_too():
    """A player that bulges halfway between two kept keys more than one move apart (as a Bezier curve may)
    though it passes every key: the fit keeps keys until no span bulges past the tolerance."""
    times, poses = staircase(90)

    def bulging(masks):
        at = key_fit.test_times(times)
        values = played(times, poses, masks, at)
        kept = np.flatnonzero(masks[:, 0])
        span = np.diff(kept)[np.clip(np.searchsorted(kept, at, side="right") - 1, 0, len(kept) - 2)]
        halfway = ~np.isin(at, times)
        values[:, 2] += np.where(halfway & (span > 1), 1.0, 0.0)
        return values

    masks = key_fit.fit_keys(times, poses, identity, tolerance=0.75, timing_tolerance=0.75, play=bulging)
    assert masks[:, 0].all()
    plain = key_fit.fit_keys(times, poses, identity, tolerance=0.75, timing_tolerance=0.75)
    assert not plain[:, 0].all()


def test_a_tip_on_the_path_a_few_moves_from_its_own_is_on_the_path():
    """Where the path crosses itself (a text) or the hand is early, the played tip lies on another move of
    the learned path than the one it is played at: up to WINDOW moves away it counts as on the path."""
    path = np.column_stack([np.arange(20, dtype=float), np.zeros(20), np.zeros(20)])
    tips = np.array([[8.5, 0.0, 0.0], [8.5, 0.3, 0.0]])
    near = np.array([3, 12])
    np.testing.assert_allclose(key_fit._near_path(tips, path, near), [0.0, 0.3], atol=1e-12)


def test_the_chalk_lifted_over_a_stretch_leaves_that_stretch_of_the_figure_far_from_the_chalk():
    """Chalk is only where two neighbouring samples both touch: the figure's point in the middle of a lift is
    half the lift's length from the chalk, not nearer by the moves into and out of it."""
    x = np.linspace(0.0, 20.0, 81)
    tips = np.column_stack([x, np.zeros(81), np.where((x > 8.0) & (x < 12.0), 3.0, 0.0)])
    touching = np.flatnonzero(tips[:, 2] == 0.0)
    before, after = x[touching[touching < 40].max()], x[touching[touching > 40].min()]
    metrics = key_fit.chalk_metrics(tips, np.ones(81, bool), [np.array([[0.0, 0.0], [20.0, 0.0]])], (0.0, 1.0))
    assert metrics[2] == pytest.approx((after - before) / 2, abs=0.01)
