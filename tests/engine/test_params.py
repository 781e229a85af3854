import math
from dataclasses import fields, replace

import pytest

from armature_rl.common.errors import ArmatureRLError
from armature_rl.drawing.figures import load_figure
from armature_rl.core.params import (PARAM_SPECS, SEED_SPEC, LearningParams, ParamSpec, load_params, params_names, spec,
                                     spec_fields)
from armature_rl.core.segments import drain, learn_segment, learn_segment_steps


def test_every_field_has_one_spec_with_its_default_and_a_finite_range():
    assert sorted(s.name for s in PARAM_SPECS) == sorted(f.name for f in fields(LearningParams))
    defaults = LearningParams()
    for s in PARAM_SPECS:
        assert getattr(defaults, s.name) == s.default, s.name
        # --step is the option's name since before the grid step was a learning parameter.
        assert s.cli == {"grid_step": "--step"}.get(s.name, "--" + s.name.replace("_", "-")) and s.label and s.help
        if s.kind == "choice":
            assert s.default in [value for value, _, _ in s.choices]
            continue
        assert math.isfinite(s.minimum) and math.isfinite(s.maximum) and s.minimum < s.maximum, s.name
        for soft in (s.soft_minimum, s.soft_maximum):
            assert soft is None or s.minimum <= soft <= s.maximum, s.name
        assert (s.precision is None) == (s.kind == "int"), s.name
    assert spec("alpha").exclusive_minimum and spec("step_cap").maximum == 100_000
    assert (SEED_SPEC.minimum, SEED_SPEC.maximum) == (0, 2**31 - 1)
    with pytest.raises(ArmatureRLError, match="unknown learning parameter 'nope'"):
        spec("nope")


def test_the_presets_are_valid_and_named():
    assert params_names() == ["fine", "thesis", "tuned"]
    assert load_params("thesis") == LearningParams()
    tuned = load_params("tuned")
    assert (tuned.gamma, tuned.goal_reward, tuned.q_init, tuned.slack) == (0.9, 100.0, "distance", 2.0)


@pytest.mark.parametrize("change,allowed", [
    ({"alpha": 0}, r"alpha = 0 is out of range: allowed \(0, 1\]"),
    ({"alpha": 1.5}, r"\(0, 1\]"), ({"alpha": 0.00001}, r"alpha = 1e-05 is out of range"),
    ({"gamma": -0.1}, r"\[0, 1\]"), ({"gamma": 1.1}, r"\[0, 1\]"),
    ({"episodes": 0}, "a whole number from 1 to 1000000"), ({"episodes": 2.5}, "episodes = 2.5"),
    ({"episodes": 10**7}, "from 1 to 1000000"), ({"step_cap": 10**12}, "step_cap = 1000000000000 .* 1 to 100000"),
    ({"tolerance": -1}, r"\[0, 1000\]"), ({"tolerance": 1e4}, r"\[0, 1000\]"),
    ({"goal_reward": 2e6}, r"\[-1000000, 1000000\]"), ({"restarts": 101}, "from 0 to 100"),
    ({"backtracks": -1}, "from 0 to 100"), ({"slack": -1}, r"\[0, 1000\], or none"),
    ({"solver": "x"}, "'qlearning' or 'planner'"), ({"q_init": None}, "'zero' or 'distance'"),
    ({"alpha": float("nan")}, "alpha must be a number"), ({"episodes": True}, "episodes must be a number"),
    ({"gamma": "0.5"}, "gamma must be a number"), ({"goal_reward": 10**400}, "goal_reward must be a number"),
])
def test_values_out_of_range_name_the_specs_range(change, allowed):
    with pytest.raises(ArmatureRLError, match=allowed):
        LearningParams(**change).validate()


def test_validate_rounds_floats_and_makes_whole_numbers_ints():
    checked = LearningParams(gamma=0.8999999761581421, episodes=300.0, tolerance=5, slack=None).validate()
    assert checked.gamma == 0.9 and checked.tolerance == 5 and checked.slack is None
    assert type(checked.episodes) is int and checked.episodes == 300
    assert LearningParams(gamma=0.8999999761581421, slack=1.99999).rounded() == LearningParams(gamma=0.9, slack=2.0)
    assert LearningParams(goal_reward=-0.00001).rounded().goal_reward == 0.0  # no negative zero
    assert math.copysign(1, LearningParams(goal_reward=-0.00001).rounded().goal_reward) == 1


def test_a_panel_value_learns_the_command_lines_string(world4):
    # Blender stores gamma 0.9 as the float32 0.8999999761581421, and learning
    # with that value unrounded gives another string on this segment.
    exact = load_params("tuned")
    float32 = replace(exact, gamma=0.8999999761581421)
    vertices = load_figure("hline").vertices(world4.rig.board_z)
    start = world4.nearest_state(vertices[0])[0]
    unrounded = drain(learn_segment_steps(world4, start, vertices[1], float32, 2)).actions
    assert unrounded != learn_segment(world4, start, vertices[1], exact, 2).actions
    panel = LearningParams.from_dict(float32.to_dict())
    assert panel == exact
    assert learn_segment(world4, start, vertices[1], panel, 2).actions == \
        learn_segment(world4, start, vertices[1], exact, 2).actions


def test_from_dict_refuses_unknown_fields_and_non_objects():
    with pytest.raises(ArmatureRLError, match="unknown learning parameter.*epsilon"):
        LearningParams.from_dict({"epsilon": 0.1})
    with pytest.raises(ArmatureRLError, match="must be a JSON object"):
        LearningParams.from_dict([])
    params = load_params("tuned")
    assert LearningParams.from_dict(params.to_dict()) == params
    assert params.budget_transitions() == 300 * 100 * 5


def test_spec_fields_makes_a_frozen_dataclass_of_the_specs_then_the_own_fields():
    specs = (ParamSpec("b", "B", "", "int", 3, 0, 9), ParamSpec("a", "A", "", "optional_float", None),
             ParamSpec("c", "C", "", "choice", "x", choices=(("x", "X", ""), ("y", "Y", ""))))

    @spec_fields(specs)
    class Settings:
        own: str = "mine"

    assert [(f.name, f.default) for f in fields(Settings)] == [("b", 3), ("a", None), ("c", "x"), ("own", "mine")]
    assert [f.type for f in fields(Settings)][:3] == ["int", "float | None", "str"]
    made = Settings(c="y")
    assert (made.b, made.a, made.c, made.own) == (3, None, "y", "mine")
    with pytest.raises(AttributeError):
        made.b = 4
