
import numpy as np
import pytest

from armature_rl.common.errors import ArmatureRLError
from armature_rl.core.rig_file import load_rig, rig_from_dict

from .oracles import arm2_closed_form, arm4_closed_form


def test_arm2_hand_computed(arm2):
    a1, a2 = arm2.links["a1"], arm2.links["a2"]
    hands = arm2.forward_kinematics([[0, 0], [90, 0], [90, 90], [0, 180]])
    expected = [[a1 + a2, 0, 0], [0, a1 + a2, 0], [-a2, a1, 0], [a1 - a2, 0, 0]]
    np.testing.assert_allclose(hands, expected, atol=1e-9)


def test_arm4_hand_computed(arm4):
    a1, a2 = arm4.links["a1"], arm4.links["a2"]
    reach = a1 + a2
    hands = arm4.forward_kinematics([[0, 0, 0, 0], [0, 90, 0, 0], [90, 90, 90, 0], [0, 0, 90, 90]])
    # eq. 5.4 by hand: all zeros hangs the arm down (y = -(a1 + a2)); yaw 90
    # swings it to +x; roll, yaw and pitch 90 point it to -x; pitch 90 with
    # the elbow at 90 lifts the upper arm to +z and folds the forearm down.
    expected = [[0, -reach, 0], [reach, 0, 0], [-reach, 0, 0], [0, a2, a1]]
    np.testing.assert_allclose(hands, expected, atol=1e-9)


@pytest.mark.parametrize("name,closed", [("arm2", arm2_closed_form), ("arm4", arm4_closed_form)])
def test_dh_product_equals_closed_form_on_the_whole_grid(name, closed):
    rig = load_rig(name)
    poses = rig.all_poses()
    closed_form = closed(poses, rig.links["a1"], rig.links["a2"])
    np.testing.assert_allclose(rig.forward_kinematics(poses), closed_form, atol=1e-9)
    frames = rig.dh_frames(poses[::97])
    np.testing.assert_allclose(frames[:, -1, :3, 3], closed_form[::97], atol=1e-9)


def test_state_space_sizes(arm2, arm4):
    assert arm2.state_count == 361 and arm2.action_count == 4
    assert arm4.state_count == 76000 and arm4.action_count == 8
    assert arm4.with_step(5).state_count == 19 * 37 * 49 * 31


def test_pose_state_round_trip(arm4):
    for state in (0, 1, 12345, 75999):
        assert arm4.state_of_pose(arm4.pose_of_state(state)) == state
    with pytest.raises(ArmatureRLError, match="not on the grid"):
        arm4.state_of_pose([5, 0, 0, 0])
    with pytest.raises(ArmatureRLError, match="4 angles"):
        arm4.state_of_pose([0, 0])


def test_other_links(arm4):
    moved = arm4.with_links([70, 55])
    np.testing.assert_allclose(moved.forward_kinematics([0, 0, 0, 0]), [[0, -125, 0]], atol=1e-9)
    with pytest.raises(ArmatureRLError, match="2 link lengths"):
        arm4.with_links([70])


def test_rig_round_trips_and_any_joint_count(arm4):
    assert rig_from_dict(arm4.to_dict()).to_dict() == arm4.to_dict()
    three = rig_from_dict({
        "id": "finger", "links": {"p": 3, "m": 2, "d": 1},
        "joints": [{"name": n, "min": 0, "max": 90, "step": 30} for n in ("j1", "j2", "j3")],
        "dh": [{"a": "p"}, {"a": "m"}, {"a": "d"}],
    })
    assert three.state_count == 64 and three.action_count == 6
    np.testing.assert_allclose(three.forward_kinematics([90, 0, 0]), [[0, 6, 0]], atol=1e-9)


def test_a_fine_grid_is_not_refused_for_its_size(arm4):
    # Nothing is allocated per grid state: 9.5 billion states are only numbered.
    fine = arm4.with_step(0.5)
    assert fine.state_count == 181 * 361 * 481 * 301 and fine.shape == (181, 361, 481, 301)
    assert fine.state_of_pose(fine.pose_of_state(fine.state_count - 1)) == fine.state_count - 1


def test_bad_rig_data_is_named():
    with pytest.raises(ArmatureRLError, match="dh row 1 names unknown link 'zz'"):
        rig_from_dict({"id": "r", "joints": [{"name": "j", "min": 0, "max": 10}], "dh": [{"a": "zz"}]})
    with pytest.raises(ArmatureRLError, match="rotation"):
        rig_from_dict({"id": "r", "joints": [{"name": "j", "min": 0, "max": 10}], "dh": [{"a": 1}],
                       "base": [[2, 0, 0], [0, 1, 0], [0, 0, 1]]})
    with pytest.raises(ArmatureRLError, match="known: arm2, arm4"):
        load_rig("arm9")


def test_dh_is_resolved_from_the_rows_as_written(arm4):
    rows = arm4.to_dict()["dh"]
    assert [row["a"] for row in rows] == [0.0, 0.0, "a1", "a2"]
    assert [link.a for link in arm4.dh] == [0.0, 0.0, 85.0, 55.0]
    moved = arm4.with_links([70, 50])
    assert moved.dh_rows == arm4.dh_rows and [link.a for link in moved.dh][2:] == [70.0, 50.0]
    assert moved.reach == pytest.approx(120.0)


def test_grids_that_64_bit_numbers_cannot_index_are_refused(arm4):
    with pytest.raises(ArmatureRLError, match="coarser step"):
        arm4.with_step(1e-320)
    for count in (12, 18):
        joints = [{"name": f"j{k}", "min": 0, "max": 180, "step": 1} for k in range(count)]
        with pytest.raises(ArmatureRLError, match="more than 64-bit numbers can index"):
            rig_from_dict({"id": "many", "joints": joints, "dh": [{"a": 1}] * count})
    joints = [{"name": f"j{k}", "min": 0, "max": 10, "step": 10} for k in range(19)]
    with pytest.raises(ArmatureRLError, match="at most 18"):
        rig_from_dict({"id": "many", "joints": joints, "dh": [{"a": 1}] * 19})


def test_a_few_poses_on_python_floats_give_the_array_paths_hands_bit_for_bit(arm2, arm4, monkeypatch):
    """Forward kinematics runs on Python floats up to `FEW_POSES` poses (`dh.few_hands`) and on numpy
    arrays above: the same hands bit for bit, signed zeros too, on arm2, arm4 and DH rows with offsets,
    twists and d of their own under a turned base (the array path is checked against the closed forms
    above)."""
    from dataclasses import replace

    from armature_rl.core import dh

    rng = np.random.default_rng(3)
    rows = tuple({"a": a, "alpha": alpha, "d": d, "theta_offset": offset} for a, alpha, d, offset in
                 [(12.5, 90.0, 0.0, 30.0), (0.0, -37.0, 8.25, 0.0), (40.0, 0.0, -3.0, -90.0), (7.0, 121.0, 1.5, 15.0)])
    turned, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    other = replace(arm4, dh_rows=rows, base=tuple(map(tuple, turned.tolist())))
    cases = []
    for rig in (arm2, arm4, other):
        width = len(rig.joints)
        for count in range(1, dh.FEW_POSES + 1):
            cases.append((rig, rng.uniform(-400.0, 400.0, (count, width))))
            cases.append((rig, rng.choice([0.0, -0.0, 90.0, -90.0, 180.0, 45.0], (count, width))))
    few = [rig.forward_kinematics(poses) for rig, poses in cases]
    monkeypatch.setattr(dh, "FEW_POSES", 0)  # every call on arrays
    for (rig, poses), hands in zip(cases, few):
        arrays = rig.forward_kinematics(poses)
        assert hands.shape == arrays.shape == (len(poses), 3)
        assert hands.tobytes() == arrays.tobytes(), (rig.id, poses[:3])


def test_a_jacobians_nudged_poses_share_the_links_before_their_joint_bit_for_bit(arm2, arm4):
    """`Rig.nudged_hands` (the numerical Jacobian's N (J + 1) hands) goes on from a pose's frame before the
    moved joint: the hands of forward kinematics of every nudged pose, bit for bit, on arm2, arm4 and DH
    rows of their own under a turned base, at sizes on both sides of `NUDGE_SHARED_MIN` and with the
    signed zeros that make it take the plain path."""
    from dataclasses import replace

    from armature_rl.core import dh

    rng = np.random.default_rng(5)
    rows = tuple({"a": a, "alpha": alpha, "d": d, "theta_offset": offset} for a, alpha, d, offset in
                 [(12.5, 90.0, 0.0, 30.0), (0.0, -37.0, 8.25, 0.0), (40.0, 0.0, -3.0, -90.0), (7.0, 121.0, 1.5, 15.0)])
    turned, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    other = replace(arm4, dh_rows=rows, base=tuple(map(tuple, turned.tolist())))
    for rig in (arm2, arm4, other):
        width = len(rig.joints)
        for count in (1, dh.NUDGE_SHARED_MIN - 1, dh.NUDGE_SHARED_MIN, 3 * dh.NUDGE_SHARED_MIN):
            for poses in (rng.uniform(-400.0, 400.0, (count, width)),
                          rng.choice([0.0, 90.0, -90.0, 180.0, 45.0], (count, width)),
                          rng.choice([0.0, -0.0, 30.0], (count, width))):
                for h in (1e-3, 0.5):
                    batch = np.repeat(poses[:, None, :], width + 1, axis=1)
                    batch[:, 1:, :] += h * np.eye(width)[None]
                    plain = rig.forward_kinematics(batch.reshape(-1, width)).reshape(count, width + 1, 3)
                    nudged = rig.nudged_hands(poses, h)
                    assert nudged.shape == plain.shape and nudged.tobytes() == plain.tobytes(), (rig.id, count, h)


def test_rigs_of_the_same_numbers_share_what_is_derived_from_them_among_the_last_few(monkeypatch):
    """`Rig.derived` is one dict for every Rig of the same `to_dict` (Blender reads the rig from its
    object again for each operator), kept for the last `SHARED_DERIVED_RIGS` rigs; a rig of other
    numbers, a -0.0 for a 0.0 included, has its own."""
    from armature_rl.core import rig as rig_module

    monkeypatch.setattr(rig_module, "_SHARED_DERIVED", {})
    first = load_rig("arm4")
    first.derived["mark"] = True
    assert load_rig("arm4").derived is first.derived and load_rig("arm4", step=5.0).derived == {}
    data = first.to_dict()
    signed = rig_from_dict({**data, "base": [[-0.0 if v == 0.0 else v for v in row] for row in data["base"]]})
    assert signed.derived == {}
    for k in range(rig_module.SHARED_DERIVED_RIGS):  # other rigs, the last used first
        load_rig("arm4", links=[v + k + 1.0 for v in first.links.values()]).derived
    assert load_rig("arm4").derived == {} and first.derived == {"mark": True}  # the first was let go
