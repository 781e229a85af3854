"""Blender properties made from the engine's specs, and the preset choices' enum items.

`spec_property` gives a parameter spec's (`armature_rl.core.params.ParamSpec`) property: its name,
default, range, precision and help, so the panel offers what the command line does;
`properties` builds `Scene.armrl` from them.  The rig and figure choices list the presets found
(shipped and the user's), each under a number that stays the same as presets come and go.
"""

from __future__ import annotations

import zlib

from bpy.props import BoolProperty, EnumProperty, FloatProperty, IntProperty, StringProperty

from ..armature_rl.drawing import figures as engine_figures
from ..armature_rl.core import rig_file as engine_rig
from ..armature_rl.common.errors import ArmatureRLError
from ..armature_rl.core.params import TEXT_LIMIT, ParamSpec
from .presets import preset_folders

# Listed first: the thesis's drawing arm and the figure of its sec. 6.3.3.
DEFAULT_RIGS = ("arm4",)
DEFAULT_FIGURE = "quartercircle"


# -- properties from parameter metadata ------------------------------------------
def spec_property(spec: ParamSpec, default=None):
    """The Blender property of one parameter spec (``default`` overrides the spec's)."""
    value = spec.default if default is None else default
    common = {"name": spec.label, "description": spec.help}
    if spec.kind == "text":
        return StringProperty(default=str(value), maxlen=TEXT_LIMIT + 1, **common)  # maxlen counts the NUL
    if spec.kind == "choice":
        return EnumProperty(items=[(v, label, text) for v, label, text in spec.choices], default=value, **common)
    if spec.kind == "int":
        bounds = {"min": int(spec.minimum), "max": int(spec.maximum)}
        if spec.soft_maximum is not None:
            bounds["soft_max"] = int(spec.soft_maximum)
        return IntProperty(default=int(value), **bounds, **common)
    minimum = float(spec.minimum)
    if spec.exclusive_minimum:
        minimum += 10.0 ** -(spec.precision or 6)
    bounds = {"min": minimum, "max": float(spec.maximum)}
    if spec.soft_minimum is not None:
        bounds["soft_min"] = float(spec.soft_minimum)
    if spec.soft_maximum is not None:
        bounds["soft_max"] = float(spec.soft_maximum)
    fallback = value if value is not None else max(minimum, 0.0)
    return FloatProperty(default=float(fallback), precision=spec.precision or 3, step=5, **bounds, **common)


def spec_annotations(specs, defaults: dict) -> dict:
    """Annotations of a PropertyGroup holding ``specs`` (an optional float adds its ``use_`` switch)."""
    annotations = {}
    for spec in specs:
        value = defaults.get(spec.name, spec.default)
        annotations[spec.name] = spec_property(spec, value)
        if spec.kind == "optional_float":
            annotations["use_" + spec.name] = BoolProperty(
                name=f"Use {spec.label}", description=f"Off: no {spec.label.lower()} ({spec.help})",
                default=value is not None)
    return annotations


# -- dynamic enum items -----------------------------------------------------------
# Blender keeps only pointers to the strings of dynamic enum items: the lists
# must stay referenced from Python, hence the module-level caches.
_rig_items_cache: list = []
_figure_items_cache: list = []


def enum_number(name: str) -> int:
    """A stable number per preset name, so a saved choice keeps its meaning
    when presets are added or removed (Blender stores the number)."""
    return zlib.crc32(name.encode("utf-8")) & 0x7FFFFFFF


def _preset_names(loader, first: tuple) -> list[str]:
    try:
        names = loader(preset_folders())
    except (ArmatureRLError, OSError):  # a broken user folder must never break drawing
        return []
    ordered = [n for n in first if n in names]
    return ordered + [n for n in names if n not in ordered]


def rig_items(self, context) -> list[tuple[str, str, str, int]]:
    global _rig_items_cache
    names = _preset_names(engine_rig.rig_names, DEFAULT_RIGS)
    _rig_items_cache = [(n, n, f"Rig preset {n!r} (presets/rigs/{n}.json)", enum_number(n))
                        for n in names] or [("NONE", "No rig presets", "No rig preset was found", 0)]
    return _rig_items_cache


def figure_items(self, context) -> list[tuple[str, str, str, int]]:
    global _figure_items_cache
    names = _preset_names(engine_figures.figure_names, engine_figures.THESIS_FIGURES)
    _figure_items_cache = [(n, n, f"Figure preset {n!r} (presets/figures/{n}.json)", enum_number(n))
                           for n in names] or [("NONE", "No figure presets", "No figure preset was found", 0)]
    return _figure_items_cache
