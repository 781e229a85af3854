"""The grid limit of a point without enumerating the grid, against exhaustive search."""

from pathlib import Path

import numpy as np
import pytest

from armature_rl.core import kinematics
from armature_rl.drawing.figures import THESIS_FIGURES, load_figure
from armature_rl.core.rig_file import load_rig, rig_from_dict

ROOT = Path(__file__).resolve().parents[2]


def figure_points(rig, noise: float, seed: int) -> np.ndarray:
    """Every thesis vertex, and each moved up to ``noise`` units off the board (near the limits too)."""
    vertices = np.concatenate([load_figure(n).vertices(rig.board_z) for n in THESIS_FIGURES])
    moved = vertices + np.random.default_rng(seed).uniform(-noise, noise, vertices.shape)
    return np.concatenate([vertices, moved])


def nearest_distances(hands: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Each point's distance to the nearest of ``hands``, by exhaustive search: the very numbers of
    ``[np.linalg.norm(hands - p, axis=1).min() for p in points]`` (the squares summed x, y, z in that
    order, the root of the least; the root is monotonic and correctly rounded), a coordinate at a
    time in preallocated arrays: 0.6 s instead of 3.9 s for the 1,067,857 hands of the 5 degree grid."""
    columns = [np.ascontiguousarray(hands[:, k]) for k in range(hands.shape[1])]
    total, part = np.empty(len(hands)), np.empty(len(hands))
    out = np.empty(len(points))
    for index, point in enumerate(points):
        np.subtract(columns[0], point[0], out=total)
        np.multiply(total, total, out=total)
        for k in range(1, len(columns)):
            np.subtract(columns[k], point[k], out=part)
            np.multiply(part, part, out=part)
            np.add(total, part, out=total)
        out[index] = np.sqrt(total.min())
    return out


@pytest.mark.parametrize("step", [10, 5])
def test_estimate_equals_exhaustive_search_on_the_10_and_5_degree_grids(arm4, step):
    rig = arm4 if step == 10 else arm4.with_step(step)
    points = figure_points(rig, 3.0, step)
    exact_states, exact = kinematics.exact_grid_limits(rig, points)
    coords, estimate = kinematics.estimate_grid_limits(rig, points)
    hands = rig.hand_positions()
    # The exhaustive answer is the true minimum ...
    np.testing.assert_allclose(exact, nearest_distances(hands, points), atol=1e-12)
    # ... the estimate is a grid pose's true distance (never below it), and equal to it here.
    states = coords @ np.array(rig.strides())
    np.testing.assert_allclose(estimate, np.linalg.norm(hands[states] - points, axis=1), atol=1e-9)
    np.testing.assert_allclose(estimate, exact, atol=1e-9)


@pytest.mark.parametrize("rig_name", ["arm4", "bench/rigs/arm7.json"])
def test_each_row_of_an_ik_call_is_its_own_solve(rig_name):
    # pen_up.travel solves its two walks side by side, a point of each per call: the same numbers as alone.
    from pathlib import Path
    from armature_rl.core.rig_file import load_rig

    rig = load_rig(rig_name if rig_name == "arm4" else str(Path(__file__).resolve().parents[2] / rig_name))
    rng = np.random.default_rng(7)
    lo, hi = kinematics.joint_limits(rig)
    seeds, pulls = (lo + rng.random((3, len(lo))) * (hi - lo) for _ in range(2))
    targets = rig.forward_kinematics(lo + rng.random((3, len(lo))) * (hi - lo)) + rng.normal(0, 3, (3, 3))
    together, left = kinematics.solve_ik(rig, targets, seeds, posture=pulls)
    for row in range(3):
        alone, alone_left = kinematics.solve_ik(rig, targets[row][None], seeds[row][None], posture=pulls[row][None])
        assert np.array_equal(alone[0], together[row]) and alone_left[0] == left[row]


def test_ik_puts_the_hand_on_reachable_points(arm4):
    targets = arm4.forward_kinematics([[20, 60, 100, 40], [50, 120, 30, 90]])
    poses, errors = kinematics.solve_ik(arm4, targets, np.full((2, 4), 45.0))
    assert errors.max() < 1e-6 and np.allclose(arm4.forward_kinematics(poses), targets, atol=1e-6)


def test_the_atlas_is_made_once_per_rig_and_step_and_cannot_be_changed(arm4):
    from armature_rl.core.rig_file import load_rig

    poses, hands = kinematics.atlas(arm4)
    assert kinematics.atlas(arm4)[0] is poses and kinematics.atlas(arm4, kinematics.atlas_step(arm4))[1] is hands
    np.testing.assert_array_equal(hands, arm4.forward_kinematics(poses))
    assert kinematics.atlas(arm4, 30.0)[0] is not poses and len(kinematics.atlas(arm4, 30.0)[0]) < len(poses)
    fresh = load_rig("arm4")
    assert kinematics.atlas(fresh)[0] is poses  # another Rig of the same numbers shares it (`Rig.derived`)
    longer = load_rig("arm4", links=[v + 1.0 for v in arm4.links.values()])
    assert kinematics.atlas(longer)[0] is not poses and not np.array_equal(kinematics.atlas(longer)[1], hands)
    with pytest.raises(ValueError):
        hands[0, 0] = 1.0


@pytest.mark.parametrize("source", ["arm4 at 1 degree", "metarig arm"])
def test_a_kept_grid_limit_estimate_is_the_one_worked_out_alone_and_in_any_batch(source, monkeypatch):
    """`estimate_grid_limits` keeps its estimates by point in `Rig.derived`: another Rig of the same
    numbers gets them without working them out again, and each is, bit for bit, the one worked out for
    its point alone; a rig of other numbers works its own out; past `KEPT_ESTIMATES` the kept ones
    are dropped and the answer is the same."""
    from armature_rl.core import rig as rig_module

    def fresh():
        return (load_rig("arm4", step=1.0) if source.startswith("arm4")
                else load_rig(str(ROOT / "bench" / "rigs" / "metarig_arm_l.json")))

    monkeypatch.setattr(rig_module, "_SHARED_DERIVED", {})
    worked = []
    work = kinematics._estimated_grid_limits
    monkeypatch.setattr(kinematics, "_estimated_grid_limits",
                        lambda rig, targets, *rest: worked.append(len(targets)) or work(rig, targets, *rest))
    rig = fresh()
    points = figure_points(rig, 3.0, 11)[::7][:10] if source.startswith("arm4") else \
        rig.forward_kinematics(np.linspace(rig.lows, [j.maximum for j in rig.joints], 8)[1:-1]) + 0.5
    points = np.array(list(dict.fromkeys(map(tuple, points.tolist()))))  # the figures share vertices
    coords, distances = kinematics.estimate_grid_limits(rig, np.concatenate([points, points[:3]]))
    assert worked == [len(points)]  # a point asked twice is worked out once
    for k, point in enumerate(points):
        alone = work(rig, point[None], kinematics.IK_STARTS, 4)
        np.testing.assert_array_equal(alone[0][0], coords[k])
        assert alone[1][0] == distances[k]
    again = kinematics.estimate_grid_limits(fresh(), points[::-1])  # another Rig of the same numbers
    assert worked == [len(points)]
    np.testing.assert_array_equal(again[0], coords[:len(points)][::-1])
    np.testing.assert_array_equal(again[1], distances[:len(points)][::-1])
    other = rig_from_dict({**rig.to_dict(), "board_z": (rig.board_z or 0.0) + 1.0})
    kinematics.estimate_grid_limits(other, points[:2])
    assert worked == [len(points), 2]  # other numbers: its own estimates
    monkeypatch.setattr(kinematics, "KEPT_ESTIMATES", 4)
    small = fresh()
    kept = small.derived[("grid limit estimates", kinematics.IK_STARTS, 4)]
    kept.clear()
    first = kinematics.estimate_grid_limits(small, points[:3])
    mixed = kinematics.estimate_grid_limits(small, points[2:5])  # one kept, two new: past the bound
    assert len(kept) == 2 and worked[-2:] == [3, 2]
    np.testing.assert_array_equal(mixed[0], coords[2:5])
    np.testing.assert_array_equal(first[1], distances[:3])


def test_a_grid_kept_for_its_limits_gives_the_limits_of_its_whole_grid_fk(arm2, arm4, monkeypatch):
    """`exact_grid_limits` keeps the hands of a small DH grid (`KEPT_GRID_STATES`) in `Rig.derived`:
    another Rig of the same numbers finds them; the states and distances are those of the grid's FK
    done again, bit for bit; the kept arrays are read-only; a grid over the size or another rig's
    numbers are not answered from them."""
    from armature_rl.core import rig as rig_module

    monkeypatch.setattr(rig_module, "_SHARED_DERIVED", {})
    first = load_rig("arm4")
    points = figure_points(first, 3.0, 1)
    kept = kinematics.exact_grid_limits(first, points)
    hands = first.derived["grid hands"]
    same = first.with_step(10.0)  # another Rig, the same numbers
    again = kinematics.exact_grid_limits(same, points)
    assert same.derived["grid hands"] is hands and all(not c.flags.writeable for chunk in hands for c in chunk[1:])
    monkeypatch.setattr(kinematics, "KEPT_GRID_STATES", 0)  # nothing kept nor read: the whole FK each call
    monkeypatch.setattr(rig_module, "_SHARED_DERIVED", {})
    fresh_rig = load_rig("arm4")
    fresh = kinematics.exact_grid_limits(fresh_rig, points)
    assert "grid hands" not in fresh_rig.derived
    for got in (kept, again):
        assert got[0].tolist() == fresh[0].tolist() and got[1].tobytes() == fresh[1].tobytes()
    monkeypatch.setattr(kinematics, "KEPT_GRID_STATES", 250_000)
    longer = arm4.with_links([86.0, 55.0])  # other numbers: its own grid
    for rig, targets in ((longer, points), (arm2, np.array([[30.0, 40.0, 0.0], [-60.0, 10.0, 0.0]]))):
        _, distances = kinematics.exact_grid_limits(rig, targets)
        assert np.array_equal(distances, nearest_distances(rig.hand_positions(), targets))
        assert rig.derived["grid hands"] is not hands

