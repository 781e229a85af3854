"""scene/store.py against real Blender: the alphabet in `scene.armrl.alphabet`, all or nothing."""

from __future__ import annotations

import json

import bpy
import pytest


def names(props):
    return [item.name for item in props.alphabet]


def test_store_replaces_same_named_items_and_selects_the_last(ext, records):
    S = ext.store
    props = bpy.context.scene.armrl
    assert S.active_item(props) is None
    assert S.store_records(props, records) == ["quartercircle", "vline"]
    assert names(props) == ["quartercircle", "vline"] and S.active_item(props).name == "vline"
    item = props.alphabet["quartercircle"]
    record = records[0]
    assert item.actions == record["actions"] and item.steps == record["metrics"]["steps"]
    assert item.rig_id == "arm4" and item.complete == record["metrics"]["complete"]
    assert item.max_vertex_error == pytest.approx(record["metrics"]["max_vertex_error"], abs=1e-5)
    assert json.loads(item.record_json) == record
    changed = json.loads(json.dumps(record))
    changed["seed"] = 99
    assert S.store_records(props, [changed]) == ["quartercircle"]
    assert names(props) == ["quartercircle", "vline"] and json.loads(item.record_json)["seed"] == 99
    assert S.active_item(props).name == "quartercircle"
    S.store_records(props, records[1:], replace_all=True)
    assert names(props) == ["vline"]
    props.alphabet_index = 5
    assert S.active_item(props) is None


@pytest.mark.parametrize("flaw", ["long name", "bad digit", "no start pose"])
def test_a_bad_record_stores_nothing(ext, records, flaw):
    S = ext.store
    props = bpy.context.scene.armrl
    S.store_records(props, records[:1])
    before = [(i.name, i.record_json) for i in props.alphabet], props.alphabet_index
    bad = records[1]
    if flaw == "long name":
        bad["figure"]["name"] = "x" * 64
    elif flaw == "bad digit":
        bad["actions"] = "0Z"
    else:
        del bad["start_pose"]
    for replace_all in (False, True):
        with pytest.raises(ext.errors.ArmatureRLError):
            S.store_records(props, [records[0], bad], replace_all=replace_all)
        assert ([(i.name, i.record_json) for i in props.alphabet], props.alphabet_index) == before


def test_records_come_back_under_the_items_names(ext, records):
    S = ext.store
    props = bpy.context.scene.armrl
    S.store_records(props, records)
    props.alphabet["vline"].name = "line"  # what double-clicking the name in the list does
    record = S.item_record(props.alphabet["line"])
    assert record["figure"]["name"] == "line" and record["actions"] == records[1]["actions"]
    assert [r["figure"]["name"] for r in S.scene_records(props)] == ["quartercircle", "line"]
    props.alphabet["line"].name = "quartercircle"
    with pytest.raises(ext.errors.ArmatureRLError, match="figures 1 and 2 of the alphabet are both named"):
        S.scene_records(props)
    props.alphabet[1].name = "line"
    props.alphabet[1].record_json = "{damaged"
    with pytest.raises(ext.errors.ArmatureRLError, match="figure 'line': its stored record is damaged"):
        S.item_record(props.alphabet[1])


def test_summary_text(ext, records):
    S = ext.store
    props = bpy.context.scene.armrl
    S.store_records(props, records)
    text = S.summary_text(props, ["quartercircle", "gone"])
    item = props.alphabet["quartercircle"]
    optimum = "?" if item.optimal_steps < 0 else item.optimal_steps
    assert text.startswith(f"Learned quartercircle: {item.steps} actions (optimum {optimum})")
    assert "gone" not in text
    assert S.summary_text(props, []) == "Nothing learned"
