"""The chain kinematics kind (armature_rl/core/chain.py) against independent products and the DH kind."""

import json
import math
from pathlib import Path

import numpy as np
import pytest

from armature_rl.core.chain import Chain
from armature_rl.common.errors import ArmatureRLError
from armature_rl.drawing.job import LearningJob
from armature_rl.drawing.tasks import Task
from armature_rl.drawing.figures import figure_from_dict
from armature_rl.core.params import LearningParams
from armature_rl.core.rig_file import load_rig, rig_from_dict
from armature_rl.core.world import GridWorld

from .oracles import bone_frames

ROOT = Path(__file__).resolve().parents[2]


def rotation(axis: str, degrees: float) -> np.ndarray:
    """Rodrigues' formula about a unit axis: a construction independent of the module's."""
    k = np.eye(3)["XYZ".index(axis)]
    t = math.radians(degrees)
    cross = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    matrix = np.eye(4)
    matrix[:3, :3] = np.eye(3) + math.sin(t) * cross + (1 - math.cos(t)) * cross @ cross
    return matrix


def translation(x, y, z) -> np.ndarray:
    matrix = np.eye(4)
    matrix[:3, 3] = (x, y, z)
    return matrix


def dh_as_chain(rig) -> dict:
    """arm4's DH rows as bones: bone k turns about its Z, its rest the previous row's
    Tz(d) Tx(a) Rx(alpha) then Rz(theta_offset); the end the last row's origin."""
    bones, after = [], np.eye(4)
    for k, link in enumerate(rig.dh):
        rest = after @ rotation("Z", link.theta_offset)
        bones.append({"name": f"b{k}", "rest": rest.tolist(), "rotation_mode": "XYZ"})
        after = translation(0, 0, link.d) @ translation(link.a, 0, 0) @ rotation("X", link.alpha)
    frame = np.eye(4)
    frame[:3, :3] = np.asarray(rig.base).T
    return {"id": "arm4_chain", "kinematics": "chain", "board_z": rig.board_z,
            "joints": [{"name": j.name, "bone": f"b{k}", "axis": "Z", "min": j.minimum, "max": j.maximum,
                        "step": j.step} for k, j in enumerate(rig.joints)],
            "bones": bones, "end_effector": {"point": after[:3, 3].tolist()}, "frame": frame.tolist()}


def test_dh_arm_as_a_chain_has_the_same_hands_on_the_whole_grid(arm4):
    chain = rig_from_dict(dh_as_chain(arm4))
    poses = arm4.all_poses()
    np.testing.assert_allclose(chain.forward_kinematics(poses), arm4.forward_kinematics(poses), atol=1e-9)
    assert chain.reach == pytest.approx(arm4.reach)
    assert GridWorld(chain).max_hand_move() == pytest.approx(GridWorld(arm4).max_hand_move())


HAND_BUILT = {
    "id": "hand_built", "kinematics": "chain", "board_z": 40.0,
    "joints": [
        {"name": "sh_x", "bone": "upper", "axis": "X", "min": -90, "max": 90, "step": 30},
        {"name": "sh_y", "bone": "upper", "axis": "Y", "min": -60, "max": 60, "step": 30},
        {"name": "sh_z", "bone": "upper", "axis": "Z", "min": -90, "max": 90, "step": 30},
        {"name": "el_x", "bone": "lower", "axis": "X", "min": 0, "max": 150, "step": 30},
        {"name": "wr_z", "bone": "hand", "axis": "Z", "min": -30, "max": 30, "step": 30},
    ],
    "bones": [
        {"name": "upper", "rest": (translation(0.1, 0.2, 1.4) @ rotation("Y", 30) @ rotation("Z", -80)).tolist(),
         "rotation_mode": "ZXY"},
        {"name": "lower", "rest": (translation(0.0, 0.3, 0.02) @ rotation("Y", 45)).tolist(),
         "rotation_mode": "QUATERNION", "fixed": [0, 12, 0]},
        {"name": "hand", "rest": (translation(0.01, 0.25, 0) @ rotation("X", 10)).tolist(),
         "rotation_mode": "YZX", "fixed": [5, -7, 0]},
    ],
    "end_effector": {"name": "chalk", "point": [0.02, 0.09, 0.01]},
    "parent": (translation(0.3, 0, 0) @ rotation("Z", 20)).tolist(),
    "frame": (translation(0.1, -0.2, 1.4) @ rotation("X", 90) @ np.diag([0.005, 0.005, 0.005, 1])).tolist(),
}


def reference_hand(data: dict, pose) -> np.ndarray:
    """The end effector by 4x4 products, one pose at a time, Euler orders spelled out."""
    angles = {b["name"]: dict(zip("XYZ", b.get("fixed", [0, 0, 0]))) for b in data["bones"]}
    for joint, angle in zip(data["joints"], pose):
        angles[joint["bone"]][joint["axis"]] = angle
    matrix = np.linalg.inv(np.asarray(data["frame"])) @ np.asarray(data.get("parent", np.eye(4)))
    for bone in data["bones"]:
        mode = bone.get("rotation_mode", "XYZ")
        order = mode if len(mode) == 3 else "XYZ"
        local = np.eye(4)
        for axis in order:  # the first letter's rotation is applied first
            local = rotation(axis, angles[bone["name"]][axis]) @ local
        matrix = matrix @ np.asarray(bone["rest"]) @ local
    return (matrix @ np.append(data["end_effector"]["point"], 1.0))[:3]


def test_chain_forward_kinematics_equals_4x4_products():
    rig = rig_from_dict(HAND_BUILT)
    rng = np.random.default_rng(3)
    lo = np.array([j.minimum for j in rig.joints])
    hi = np.array([j.maximum for j in rig.joints])
    poses = lo + (hi - lo) * rng.random((40, len(lo)))
    expected = np.array([reference_hand(HAND_BUILT, pose) for pose in poses])
    np.testing.assert_allclose(rig.forward_kinematics(poses), expected, atol=1e-9)
    frames = bone_frames(rig.chain, poses)
    np.testing.assert_allclose((frames[:, -1] @ np.append(HAND_BUILT["end_effector"]["point"], 1.0))[:, :3],
                               expected, atol=1e-9)
    assert rig.unit == pytest.approx(0.005)
    # The lever arms bound every joint's effect: the hand's largest move per action holds.
    world = GridWorld(rig)
    moves = [np.linalg.norm(np.diff(rig.forward_kinematics(
        np.repeat(poses[:1], 2, axis=0) + np.outer([0, 1], np.eye(len(lo))[k] * 30)), axis=0))
        for k in range(len(lo))]
    assert max(moves) <= world.max_hand_move() + 1e-9


def test_chain_rig_round_trips_and_learns():
    rig = rig_from_dict(HAND_BUILT)
    again = rig_from_dict(rig.to_dict())
    assert again.to_dict() == rig.to_dict()
    assert [j.bone for j in rig.joints] == ["upper", "upper", "upper", "lower", "hand"]
    start = rig.forward_kinematics([[0, 0, 0, 60, 0]])[0]
    goal = rig.forward_kinematics([[30, 0, -30, 90, 0]])[0]
    figure = figure_from_dict({"name": "reach", "kind": "polyline", "points": [start[:2].tolist(), goal[:2].tolist()]})
    job = LearningJob(GridWorld(rig), [Task(figure, rig.state_of_pose([0, 0, 0, 60, 0]), (start, goal))],
                      LearningParams(solver="planner"))
    job.run()
    assert job.results[0].complete


@pytest.mark.parametrize("change,message", [
    (lambda d: d["joints"][0].update(axis="W"), "'axis' must be X, Y or Z"),
    (lambda d: d["joints"][0].update(bone="nope"), "'bone' must name one of"),
    (lambda d: d["joints"][1].update(axis="X"), "already a joint"),
    (lambda d: d["joints"].reverse(), "follow the bones' order"),
    (lambda d: d["bones"][1].update(rotation_mode="XXY"), "rotation_mode must be one of"),
    (lambda d: d["bones"][0].update(rest=np.diag([1, 2, 1, 1]).tolist()), "uniform scale"),
    (lambda d: d["bones"][0].update(rest=[[1, 0], [0, 1]]), "4x4 matrix"),
    (lambda d: d.update(unit=0.01), "is not the frame's scale"),
    (lambda d: d.update(kinematics="spline"), "'kinematics' must be"),
    (lambda d: d.pop("bones"), "needs a non-empty list 'bones'"),
])
def test_bad_chain_rigs_are_refused(change, message):
    data = {**HAND_BUILT, "joints": [dict(j) for j in HAND_BUILT["joints"]],
            "bones": [dict(b) for b in HAND_BUILT["bones"]]}
    change(data)
    with pytest.raises(ArmatureRLError, match=message):
        rig_from_dict(data)


def test_dh_rigs_are_unchanged_by_the_chain_kind():
    rig = load_rig("arm4")
    assert rig.chain is None and "kinematics" not in rig.to_dict()


@pytest.mark.parametrize("source", ["hand built", "metarig arm"])
def test_a_jacobians_nudged_poses_on_a_chain_share_the_bones_before_their_joint_bit_for_bit(source):
    """`Chain.nudged_hands`: the hands of `forward_kinematics` of each pose and of it nudged at each joint,
    bit for bit, on a hand-built chain (held angles, a quaternion bone) and the metarig's 6-DOF arm;
    None (the caller's plain batch) where a signed zero would differ."""
    rig = (rig_from_dict(HAND_BUILT) if source == "hand built"
           else load_rig(str(ROOT / "bench" / "rigs" / "metarig_arm_l.json")))
    lo, hi = rig.lows, np.array([j.maximum for j in rig.joints])
    width = len(lo)
    rng = np.random.default_rng(7)
    for count in (1, 2, 17, 150):
        for poses in (lo + (hi - lo) * rng.random((count, width)),
                      rng.choice([0.0, 30.0, -45.0, 90.0], (count, width))):
            for h in (1e-3, 0.5):
                batch = np.repeat(poses[:, None, :], width + 1, axis=1)
                batch[:, 1:, :] += h * np.eye(width)[None]
                plain = rig.forward_kinematics(batch.reshape(-1, width)).reshape(count, width + 1, 3)
                nudged = rig.chain.nudged_hands(poses, h)
                assert nudged.shape == plain.shape and nudged.tobytes() == plain.tobytes(), (count, h)
                assert rig.nudged_hands(poses, h).tobytes() == plain.tobytes()
    signed = np.zeros((3, width))
    signed[1, 0] = -0.0
    assert rig.chain.nudged_hands(signed, 1e-3) is None


@pytest.mark.parametrize("source", ["hand built", "metarig arm", "a bone held still"])
def test_a_chains_hands_of_many_states_share_the_bones_products_bit_for_bit(source, monkeypatch):
    """`GridWorld.hands_of` on a chain (`Chain.prefix_kinematics`, from `world.PREFIX_KINEMATICS_MIN`
    states): each bone's products made once per distinct prefix of the states' joints give the hands of
    `forward_kinematics`, bit for bit, on states that share their shoulder (a corridor's), on states
    that share nothing, and on states asked twice; a chain whose middle bone has no joint too."""
    from armature_rl.core import world as world_module

    data = (HAND_BUILT if source != "metarig arm"
            else json.loads((ROOT / "bench" / "rigs" / "metarig_arm_l.json").read_text(encoding="utf-8")))
    if source == "a bone held still":
        data = json.loads(json.dumps(data))
        data["joints"] = [j for j in data["joints"] if j["bone"] != "lower"]
    rig = rig_from_dict(data)
    if rig.step is None or rig.step > 10:
        rig = rig.with_step(10.0 if source == "metarig arm" else 5.0)
    world = GridWorld(rig)
    rng = np.random.default_rng(3)
    walk = np.cumsum(rng.integers(-1, 2, (3000, len(rig.joints))) * (rng.random((3000, 1)) < 0.2), axis=0)
    coords = np.clip(walk + np.array(rig.shape) // 2, 0, np.array(rig.shape) - 1)
    tube = coords @ np.array(world.strides, dtype=np.int64)
    scattered = rng.integers(0, rig.state_count, 2000)
    used = []
    shared_of = Chain.prefix_kinematics
    monkeypatch.setattr(Chain, "prefix_kinematics", lambda chain, *args: used.append(1) or shared_of(chain, *args))
    for states in (tube, scattered, np.concatenate([tube[:400], tube[:400]])):
        assert len(states) >= world_module.PREFIX_KINEMATICS_MIN
        plain = rig.forward_kinematics(world.poses_of(states))
        assert world.hands_of(states).tobytes() == plain.tobytes()
    assert len(used) == 3
    prefixes = [tube // world.strides[j] if j >= 0 else np.zeros_like(tube) for j in rig.chain.prefix_joints]
    shared = rig.chain.prefix_kinematics(world.poses_of(tube), prefixes)
    assert shared.tobytes() == rig.forward_kinematics(world.poses_of(tube)).tobytes()
