"""Every panel's, menu's and list's draw() run against a recording stand-in for ``layout``.

Headless Blender draws no interface, so nothing else ever runs these functions. The stand-in is the
one sanctioned fake of this code base: it only records, and it refuses what a real UILayout would
refuse or silently draw wrong: a method or attribute UILayout does not have, a ``prop`` naming no
property of its data, an ``operator`` or ``menu`` that is not registered (or an operator property it
does not have), a ``prop_search`` or ``template_list`` on no collection.  Drawn across the panel's
states: no rig, our rig, a user's chain, training running, an alphabet with figures, each task, each
bake setting that greys a field.
"""

from __future__ import annotations

import importlib
from types import SimpleNamespace

import bpy
import pytest
from _helpers import create_rig, props, train

from .test_chain import metarig, rigify  # noqa: F401 - a fixture

LAYOUT = bpy.types.UILayout.bl_rna
FUNCTIONS = set(LAYOUT.functions.keys())
ATTRIBUTES = set(LAYOUT.properties.keys())


class Misdrawn(AssertionError):
    """What the interface would refuse or draw wrong."""


def _rna_properties(data) -> dict:
    return {p.identifier: p for p in data.bl_rna.properties}


class OperatorProperties:
    """What ``layout.operator`` returns: setting a property checks the operator has it."""

    def __init__(self, idname: str, names: set):
        object.__setattr__(self, "_idname", idname)
        object.__setattr__(self, "_names", names)

    def __setattr__(self, name, value):
        if name not in self._names:
            raise Misdrawn(f"operator {self._idname} has no property {name!r} (it has {sorted(self._names)})")


class Layout:
    """A recording UILayout: every call is checked against bpy's own definitions, then recorded."""

    def __init__(self, calls: list):
        object.__setattr__(self, "_calls", calls)

    def __setattr__(self, name, value):
        if name not in ATTRIBUTES:
            raise Misdrawn(f"UILayout has no attribute {name!r}")
        object.__setattr__(self, name, value)

    def __getattr__(self, name):
        if name not in FUNCTIONS:
            raise Misdrawn(f"UILayout has no function {name!r}")
        check = getattr(Layout, f"_check_{name}", None)  # on the class: no recursion into __getattr__

        def call(*args, **kwargs):
            result = check(*args, **kwargs) if check is not None else None
            self._calls.append((name, args, kwargs))
            if name in {"row", "column", "box", "split", "column_flow", "grid_flow"}:
                return Layout(self._calls)
            return result

        return call

    @staticmethod
    def _check_prop(data, name, **_kwargs):
        if name not in _rna_properties(data):
            raise Misdrawn(f"prop: {type(data).__name__} has no property {name!r}")

    @staticmethod
    def _check_operator(idname, **_kwargs):
        module, _dot, name = idname.partition(".")
        try:
            rna = getattr(getattr(bpy.ops, module), name).get_rna_type()
        except (AttributeError, KeyError) as error:
            raise Misdrawn(f"operator: {idname!r} is not a registered operator") from error
        return OperatorProperties(idname, {p.identifier for p in rna.properties if p.identifier != "rna_type"})

    @staticmethod
    def _check_prop_search(data, name, search_data, search_name, **_kwargs):
        Layout._check_prop(data, name)
        searched = _rna_properties(search_data).get(search_name)
        if searched is None or searched.type != 'COLLECTION':
            raise Misdrawn(f"prop_search: {type(search_data).__name__}.{search_name} is not a collection")

    @staticmethod
    def _check_menu(menu, **_kwargs):
        if not hasattr(bpy.types, menu):
            raise Misdrawn(f"menu: {menu!r} is not a registered menu")

    @staticmethod
    def _check_template_list(listtype, _list_id, data, name, active_data, active_name, **_kwargs):
        if not hasattr(bpy.types, listtype):
            raise Misdrawn(f"template_list: {listtype!r} is not a registered list")
        prop = _rna_properties(data).get(name)
        if prop is None or prop.type != 'COLLECTION':
            raise Misdrawn(f"template_list: {name!r} is not a collection")
        active = _rna_properties(active_data).get(active_name)
        if active is None or active.type != 'INT':
            raise Misdrawn(f"template_list: {active_name!r} is not an index")


def panels(ext):
    return importlib.import_module(f"{ext.module}.ui.panels").CLASSES


def draw_all(ext) -> list:
    """Every panel's draw (and header preset) and the presets menu; the calls recorded."""
    calls = []
    for cls in panels(ext):
        if cls.poll(bpy.context):
            cls.draw(SimpleNamespace(layout=Layout(calls)), bpy.context)
            if hasattr(cls, "draw_header_preset"):
                cls.draw_header_preset(SimpleNamespace(layout=Layout(calls)), bpy.context)
    menu, = importlib.import_module(f"{ext.module}.ui.menus").CLASSES
    menu.draw(SimpleNamespace(layout=Layout(calls)), bpy.context)
    return calls


def drawn(calls, kind: str) -> list:
    return [args[0] if kind in {"operator", "menu"} else args[1] for name, args, _kw in calls if name == kind]


def draw_list_items(ext) -> list:
    calls = []
    lst, = importlib.import_module(f"{ext.module}.ui.lists").CLASSES
    p = props()
    for layout_type in ("DEFAULT", "COMPACT", "GRID"):
        for index, item in enumerate(p.alphabet):
            lst.draw_item(SimpleNamespace(layout_type=layout_type), bpy.context, Layout(calls), p, item, 0, p,
                          "alphabet_index", index)
    return calls


def test_the_stand_in_refuses_a_misspelt_name(ext):
    layout = Layout([])
    with pytest.raises(Misdrawn, match="no property 'rig_presett'"):
        layout.prop(props(), "rig_presett")
    with pytest.raises(Misdrawn, match="not a registered operator"):
        layout.operator("armrl.create_rigg")
    with pytest.raises(Misdrawn, match="has no property 'att'"):
        layout.operator("armrl.preview").att = 'START'
    with pytest.raises(Misdrawn, match="not a collection"):
        layout.prop_search(props(), "chain_first", bpy.context.scene, "frame_end")
    with pytest.raises(Misdrawn, match="no function"):
        layout.propp(props(), "task")
    with pytest.raises(Misdrawn, match="no attribute"):
        layout.enable = False
    with pytest.raises(Misdrawn, match="not a registered menu"):
        layout.menu("ARMRL_MT_nothing")


def test_the_panels_draw_with_no_rig_and_each_task(ext):
    p = props()
    for task in ('FIGURE', 'ALPHABET', 'CURSOR', 'EMPTY', 'TEXT'):
        p.task = task
        calls = draw_all(ext)
        fields = drawn(calls, "prop")
        assert {"rig_preset", "armature", "chain_armature", "task", "solver", "seed"} <= set(fields)
        assert ("figure" in fields) == (task == 'FIGURE') and ("target" in fields) == (task == 'EMPTY')
        assert ("text" in fields) == (task == 'TEXT')
        ops = drawn(calls, "operator")
        assert "armrl.train" in ops and "armrl.create_rig" in ops and "armrl.use_chain" in ops
        assert "armrl.cancel_train" not in ops and "armrl.preview" not in ops  # no figure yet
        assert drawn(calls, "menu") == ["ARMRL_MT_learning_presets"] * 2  # the header's and the field's


def test_the_panels_draw_on_our_rig_with_an_alphabet_and_every_bake_setting(ext):
    create_rig()
    train("quartercircle")
    p = props()
    for timing in ('SPEED', 'FRAMES'):
        for bake_all in (False, True):
            for interpolation in ('CONSTANT', 'LINEAR', 'BEZIER'):
                p.timing, p.bake_all, p.interpolation = timing, bake_all, interpolation
                calls = draw_all(ext)
                ops = drawn(calls, "operator")
                assert ops.count("armrl.preview") == 2 and "armrl.bake" in ops and "armrl.export_fbx" in ops
                assert {"bake_all", "build_traces", "wipe"} <= set(drawn(calls, "prop"))
    assert any(name == "template_list" for name, _args, _kw in calls)
    listed = draw_list_items(ext)
    assert [args[1] for name, args, _kw in listed if name == "prop"] == ["name", "name"]  # DEFAULT, COMPACT
    assert sum(1 for name, _a, _kw in listed if name == "label") == 2 * 3 + 1  # three labels each, GRID's one


def test_the_panels_draw_on_a_users_chain_and_while_training(rigify, ext):
    obj = metarig()
    p = props()
    p.chain_armature = obj
    calls = draw_all(ext)
    assert [args[3] for name, args, _kw in calls if name == "prop_search"] == ["bones", "bones"]
    assert drawn(calls, "prop_search") == ["chain_first", "chain_last"]
    assert {"chain_end_effector", "chain_board", "mute_constraints"} <= set(drawn(calls, "prop"))
    p.chain_first, p.chain_last = "upper_arm.L", "hand.L"
    assert bpy.ops.armrl.use_chain() == {'FINISHED'}
    draw_all(ext)
    # Training running: Cancel and the progress bar instead of Train; the task's fields locked.
    p.task, p.figure, p.solver = 'FIGURE', "quartercircle", 'planner'
    training = importlib.import_module(f"{ext.module}.scene.training")
    session = training.start_session(bpy.context)
    try:
        calls = draw_all(ext)
        ops = drawn(calls, "operator")
        assert "armrl.cancel_train" in ops and "armrl.train" not in ops
        assert any(name == "progress" for name, _args, _kw in calls)
    finally:
        training.end_session(session, "cancelled by the test", 0.0)
    assert "armrl.train" in drawn(draw_all(ext), "operator")
