"""properties.py against real Blender: `Scene.armrl`'s settings are generated from the specs.

The learning settings come from the engine's `PARAM_SPECS` (and `SEED_SPEC`),
the bake settings from `BAKE_SPECS`: every spec has its property, with the
spec's label, help and range, and the panel learns what the command line learns.
"""

from __future__ import annotations

import bpy
import pytest
from _helpers import create_rig, props


def rna():
    return props().bl_rna.properties


def all_specs(ext):
    params = ext.engine.params
    return (*params.PARAM_SPECS, params.SEED_SPEC, *ext.engine.timeline.BAKE_SPECS)


def assert_property_of_spec(prop, spec):
    assert prop.name == spec.label and prop.description == spec.help, spec.name
    if spec.kind == "text":
        assert prop.type == 'STRING' and prop.default == spec.default, spec.name
        return
    if spec.kind == "choice":
        assert prop.type == 'ENUM', spec.name
        assert [(i.identifier, i.name, i.description) for i in prop.enum_items] == list(spec.choices)
        return
    assert prop.type == ('INT' if spec.kind == "int" else 'FLOAT'), spec.name
    minimum = spec.minimum
    if spec.exclusive_minimum:
        assert prop.hard_min > spec.minimum, spec.name
        minimum = spec.minimum + 10.0 ** -spec.precision
    assert prop.hard_min == pytest.approx(minimum, rel=1e-6, abs=1e-9), spec.name
    assert prop.hard_max == pytest.approx(spec.maximum, rel=1e-6), spec.name
    if spec.soft_maximum is not None:
        assert prop.soft_max == pytest.approx(spec.soft_maximum, rel=1e-6), spec.name
    if spec.soft_minimum is not None:
        assert prop.soft_min == pytest.approx(spec.soft_minimum, rel=1e-6), spec.name
    if spec.kind != "int":
        assert prop.precision == (spec.precision or 3), spec.name


def test_every_spec_has_its_property_with_the_specs_range(ext):
    properties = rna()
    for spec in all_specs(ext):
        assert spec.name in properties, spec.name
        assert_property_of_spec(properties[spec.name], spec)
        if spec.kind == "optional_float":
            switch = properties["use_" + spec.name]
            assert switch.type == 'BOOLEAN' and spec.label.lower() in switch.description
    assert properties["solver"].enum_items["planner"].name == "Planner (exact, not learned)"
    # The add-on preferences' default frame count is the bake spec's too.
    preferences = bpy.context.preferences.addons[ext.module].preferences
    (spec,) = [s for s in ext.engine.timeline.BAKE_SPECS if s.name == "frames_per_action"]
    assert_property_of_spec(preferences.bl_rna.properties["frames_per_action"], spec)
    assert preferences.frames_per_action == spec.default == 6


def test_every_property_has_a_tooltip(ext):
    scene_rna = props().bl_rna
    figure_rna = scene_rna.properties["alphabet"].fixed_type
    for group in (scene_rna, figure_rna):
        for prop in group.properties:
            if prop.identifier in {"rna_type", "name"}:
                continue
            assert prop.description, f"{group.identifier}.{prop.identifier} has no description"
    assert props().rig_preset == "arm4" and props().figure == "quartercircle"


def test_a_new_scene_starts_at_the_fine_preset(ext):
    params = ext.engine.params
    assert props().learning_params() == params.load_params(ext.properties.DEFAULT_PRESET)
    assert ext.properties.DEFAULT_PRESET == "fine"
    assert props().seed == params.SEED_SPEC.default
    for spec in ext.engine.timeline.BAKE_SPECS:
        assert getattr(props(), spec.name) == pytest.approx(spec.default), spec.name


def test_floats_read_back_as_typed(ext):
    p = props()
    p.gamma = 0.9
    assert p.gamma != 0.9  # Blender keeps 32 bits ...
    assert p.learning_params().gamma == 0.9  # ... the learning gets what was typed
    p.alpha, p.tolerance, p.goal_reward = 0.3, 4.7, 12.3
    params = p.learning_params()
    assert (params.alpha, params.tolerance, params.goal_reward) == (0.3, 4.7, 12.3)
    p.use_slack = False
    assert p.learning_params().slack is None
    p.use_slack, p.slack = True, 1.1
    assert p.learning_params().slack == 1.1


def test_apply_params_round_trips_every_preset(ext):
    params = ext.engine.params
    for name in params.params_names():
        preset = params.load_params(name)
        props().apply_params(preset)
        assert props().learning_params() == preset, name


def test_panel_settings_are_clamped_to_their_ranges(ext):
    p = props()
    p.alpha, p.gamma, p.episodes, p.tolerance, p.step_cap, p.restarts = 0.0, 2.0, 0, -1.0, 0, 500
    assert 0 < p.alpha <= 1 and p.gamma == 1.0 and p.episodes == 1 and p.tolerance == 0.0
    assert p.step_cap == 1 and p.restarts == 100
    p.learning_params()  # what the clamped settings give is always valid
    p.frames_per_action, p.start_frame = 0, -3
    assert p.frames_per_action == 1 and p.start_frame == 0


def test_the_panel_learns_the_command_lines_strings(ext):
    """`python -m armature_rl learn --figure hline --preset tuned --seed 0`, run in-process by the
    engine's own parser and setup, learns the string the panel learns with the same settings."""
    cli = ext.engine.cli
    args = cli.make_parser().parse_args(["learn", "--figure", "hline", "--preset", "tuned", "--seed", "0"])
    world, params = cli.learning_setup(args)
    figures = ext.engine.cli_options.figures_from_args(args)
    from_cli, _results = ext.engine.cli_run.run_learning(world, [ext.engine.tasks.Task(f) for f in figures],
                                                         params, args.seed, quiet=True)
    create_rig()
    p = props()
    p.gamma, p.episodes = 0.5, 7  # anything: the preset sets it all back
    assert bpy.ops.armrl.apply_preset(preset="tuned") == {'FINISHED'}
    p.task, p.figure, p.seed = 'FIGURE', "hline", 0
    assert bpy.ops.armrl.train() == {'FINISHED'}
    item = p.alphabet["hline"]
    assert p.learning_params() == params
    assert item.actions == from_cli[0]["actions"] and len(item.actions) > 0
    record = ext.store.item_record(item)
    assert record["params"] == from_cli[0]["params"] and record["seed"] == 0
