"""The add-on's state: `Scene.armrl` (settings, training status, the learned
alphabet) and the add-on preferences.

The learning settings and the bake settings are generated from the engine's
parameter metadata (`armature_rl.core.params.PARAM_SPECS`) and the bake's
(`armature_rl.motion.timeline.BAKE_SPECS`): name, default, range, precision and help come
from there, so the command line and the panel offer the same options.  The
alphabet lives in the scene, so it is saved in the .blend file and is part
of undo.
"""

from __future__ import annotations

import bpy
from bpy.props import (
    BoolProperty,
    CollectionProperty,
    EnumProperty,
    FloatProperty,
    IntProperty,
    PointerProperty,
    StringProperty,
)

from .armature_rl.core.params import PARAM_SPECS, SEED_SPEC, LearningParams, load_params
from .armature_rl.writing.sketch import SKETCH_SPECS, SketchOptions
from .armature_rl.writing.text_job import TEXT_SPECS, TextOptions
from .scene.convention import is_rig_object
from .scene.presets import ADDON_PACKAGE, user_preset_folder
from .scene.property_specs import DEFAULT_FIGURE, DEFAULT_RIGS, enum_number, figure_items, rig_items, spec_annotations
from .armature_rl.motion.timeline import BAKE_SPECS

# The panel starts at this learning preset.
DEFAULT_PRESET = "fine"


def _poll_rig_object(self, obj) -> bool:
    return is_rig_object(obj)


def _poll_armature(self, obj) -> bool:
    return obj.type == 'ARMATURE'


def _poll_mesh(self, obj) -> bool:
    return obj.type == 'MESH'


def _poll_empty(self, obj) -> bool:
    return obj.type == 'EMPTY'


# -- property groups --------------------------------------------------------------
class ARMRL_PG_figure(bpy.types.PropertyGroup):
    """One learned figure of the alphabet (the engine's record, plus copies for the list)."""

    # `name` is the figure's name (PropertyGroup's own name property).
    actions: StringProperty(
        name="Actions",
        description="The learned action string: one digit per action (joint k up = 2k, down = 2k+1)",
        default="",
    )
    record_json: StringProperty(
        name="Record",
        description="The engine's whole record of this figure, as JSON (what Export Alphabet writes)",
        default="",
    )
    rig_id: StringProperty(
        name="Rig",
        description="Id of the rig preset the figure was learned on",
        default="",
    )
    max_vertex_error: FloatProperty(
        name="Max Vertex Error",
        description="Largest distance from a figure vertex to where the hand is when it should be there "
                    "(thesis units)",
        default=0.0, min=0.0,
    )
    steps: IntProperty(
        name="Steps",
        description="Number of actions in the learned string",
        default=0, min=0,
    )
    optimal_steps: IntProperty(
        name="Optimal Steps",
        description="Fewest actions that reach every vertex on the same grid (-1: unknown, "
                    "a vertex has no grid pose within the tolerance)",
        default=-1, min=-1,
    )
    chalk_error: FloatProperty(
        name="Chalk Error",
        description="Largest distance between the chalk line and the ideal figure, either way "
                    "(thesis units; -1: nothing drawn, or not a figure)",
        default=-1.0, min=-1.0,
    )
    contact_share: FloatProperty(
        name="Contact",
        description="Share of the drawing the chalk touches the board (-1: not a figure)",
        default=-1.0, min=-1.0, max=1.0, subtype='FACTOR',
    )
    complete: BoolProperty(
        name="Complete",
        description="Every segment reached its vertex within the tolerance",
        default=False,
    )
    frame_start: IntProperty(
        name="First Frame",
        description="First frame of this figure's baked action (0: not baked)",
        default=0, min=0,
    )
    frame_end: IntProperty(
        name="Last Frame",
        description="Last frame of this figure's baked action (0: not baked)",
        default=0, min=0,
    )


TASKS = (
    ('FIGURE', "Figure", "Learn one figure, segment by segment", 'CURVE_BEZCURVE', 0),
    ('ALPHABET', "Whole Alphabet", "Learn the thesis's seven figures, in its order", 'LINENUMBERS_ON', 1),
    ('CURSOR', "Reach 3D Cursor", "Move the hand from the current pose to the 3D cursor "
                                  "(the thesis's own task, sec. 5.3)", 'PIVOT_CURSOR', 2),
    ('EMPTY', "Reach Empty", "Move the hand from the current pose to an Empty object", 'EMPTY_AXIS', 3),
    ('TEXT', "Write Text", "Write a text on the board, pen up between strokes (the thesis's future work, "
                           "sec. 7.2.2)", 'FONT_DATA', 4),
    ('SKETCH', "Draw Object", "Draw a Curve, Text or Grease Pencil object's strokes on the board, pen up "
                              "between them", 'OUTLINER_OB_GREASEPENCIL', 5),
)
# The sketch's own settings (its centre and pen lift are the text's).
SKETCH_ONLY_SPECS = tuple(spec for spec in SKETCH_SPECS if spec.name not in {s.name for s in TEXT_SPECS})


def _poll_sketch(self, obj) -> bool:
    return obj.type in ('CURVE', 'FONT', 'GPENCIL', 'GREASEPENCIL')


class ARMRL_PG_scene(bpy.types.PropertyGroup):
    """Armature RL settings and alphabet of one scene (`scene.armrl`).

    The learning and bake settings are added from their specs below the class.
    """

    rig_preset: EnumProperty(
        name="Rig Preset",
        description="Which arm Create Rig builds: arm4 (thesis ch. 5, draws on the board) "
                    "or arm2 (ch. 4, reach tasks only)",
        items=rig_items,
        default=enum_number(DEFAULT_RIGS[0]),
    )
    armature: PointerProperty(
        name="Rig",
        description="The Armature RL rig that learns, is posed and gets the keyframes",
        type=bpy.types.Object,
        poll=_poll_rig_object,
    )
    chain_armature: PointerProperty(
        name="Armature",
        description="Your own armature (a Rigify rig, a Mixamo-style import, any armature) whose bone chain "
                    "learns and gets the keys",
        type=bpy.types.Object,
        poll=_poll_armature,
    )
    chain_first: StringProperty(
        name="First Bone",
        description="The chain's first bone (the shoulder: upper_arm.L on a Rigify metarig)",
        default="",
    )
    chain_last: StringProperty(
        name="Last Bone",
        description="The chain's last bone (hand.L on a Rigify metarig); its tail is the hand unless an end "
                    "effector is given",
        default="",
    )
    chain_end_effector: StringProperty(
        name="End Effector",
        description="Optional: a bone (its tail) or an object (its origin, a chalk held in the hand) that draws",
        default="",
    )
    chain_board: PointerProperty(
        name="Board",
        description="Optional: your own plane to draw on (else a board is made in front of the shoulder)",
        type=bpy.types.Object,
        poll=_poll_mesh,
    )
    mute_constraints: BoolProperty(
        name="Mute Constraints",
        description="Mute the constraints on your chain that would override the bake's keys (an active IK), "
                    "for the bake; off: Bake refuses while they are active",
        default=True,
    )
    task: EnumProperty(
        name="Task",
        description="What Train learns",
        items=TASKS,
        default='FIGURE',
    )
    text: StringProperty(
        name="Text",
        description="What Write writes on the board (\\n breaks a line; long lines break between words)",
        default="HELLO WORLD",
    )
    sketch_object: PointerProperty(
        name="Object",
        description="The Curve, Text or Grease Pencil object whose strokes the arm draws (projected onto the "
                    "board along its normal)",
        type=bpy.types.Object,
        poll=_poll_sketch,
    )
    figure: EnumProperty(
        name="Figure",
        description="The figure to learn",
        items=figure_items,
        default=enum_number(DEFAULT_FIGURE),
    )
    target: PointerProperty(
        name="Target",
        description="The Empty whose location the hand learns to reach",
        type=bpy.types.Object,
        poll=_poll_empty,
    )
    build_traces: BoolProperty(
        name="Traces",
        description="Also build a growing chalk trace of the hand for every baked figure",
        default=True,
    )
    wipe: BoolProperty(
        name="Wipe Between Figures",
        description="Wipe each figure's chalk off the board when the next figure starts",
        default=True,
    )
    bake_all: BoolProperty(
        name="All Figures",
        description="Bake every figure of the alphabet one after the other, not only the active one",
        default=False,
    )
    progress: FloatProperty(
        name="Progress",
        description="Progress of the running training (read-only)",
        default=0.0, min=0.0, max=1.0, subtype='FACTOR',
    )
    status: StringProperty(
        name="Status",
        description="What the last training did or is doing",
        default="",
    )
    alphabet: CollectionProperty(
        name="Alphabet",
        description="The learned figures (the Alphabet of Movement), saved with the .blend file",
        type=ARMRL_PG_figure,
    )
    alphabet_index: IntProperty(
        name="Active Figure",
        description="The figure of the alphabet that Bake, Preview and Remove act on",
        default=0, min=0,
    )

    def learning_params(self) -> LearningParams:
        """The panel's learning settings, rounded to their declared precision and checked by the engine.

        Blender stores floats in 32 bits (gamma 0.9 reads back as
        0.8999999761581421); rounding makes the panel learn the command line's strings.
        """
        values = {}
        for spec in PARAM_SPECS:
            value = getattr(self, spec.name)
            if spec.kind == "optional_float" and not getattr(self, "use_" + spec.name):
                value = None
            values[spec.name] = value
        return LearningParams.from_dict(values).rounded()

    def text_options(self) -> TextOptions:
        """The panel's text settings, rounded to their declared precision and checked by the engine."""
        return TextOptions(**{spec.name: spec.rounded(getattr(self, spec.name)) for spec in TEXT_SPECS}).validate()

    def sketch_options(self) -> SketchOptions:
        """The panel's sketch settings (its centre and lift the text's), checked by the engine."""
        return SketchOptions(**{spec.name: spec.rounded(getattr(self, spec.name)) for spec in SKETCH_SPECS}).validate()

    def apply_params(self, params: LearningParams) -> None:
        for spec in PARAM_SPECS:
            value = getattr(params, spec.name)
            if spec.kind == "optional_float":
                setattr(self, "use_" + spec.name, value is not None)
                if value is None:
                    continue
            setattr(self, spec.name, value)


ARMRL_PG_scene.__annotations__.update(spec_annotations(PARAM_SPECS, load_params(DEFAULT_PRESET).to_dict()))
ARMRL_PG_scene.__annotations__.update(spec_annotations((SEED_SPEC,), {}))
ARMRL_PG_scene.__annotations__.update(spec_annotations(BAKE_SPECS, {}))
ARMRL_PG_scene.__annotations__.update(spec_annotations(TEXT_SPECS, {}))
ARMRL_PG_scene.__annotations__.update(spec_annotations(SKETCH_ONLY_SPECS, {}))


class ARMRL_AddonPreferences(bpy.types.AddonPreferences):
    bl_idname = ADDON_PACKAGE

    def draw(self, context):
        layout = self.layout
        layout.prop(self, "frames_per_action")
        folder = user_preset_folder(create=True)
        col = layout.column(align=True)
        col.label(text="User presets (rigs/, figures/, learning/ with JSON files; shadow shipped ones):")
        row = col.row(align=True)
        row.label(text=folder or "(no user folder: the add-on is not installed as an extension)",
                  icon='FILE_FOLDER')
        if folder:
            row.operator("wm.path_open", text="", icon='FILEBROWSER').filepath = folder


# The default a scene gets when its first rig is created: the bake spec's range and help.
ARMRL_AddonPreferences.__annotations__.update(
    spec_annotations([spec for spec in BAKE_SPECS if spec.name == "frames_per_action"], {}))

CLASSES = (
    ARMRL_PG_figure,
    ARMRL_PG_scene,
    ARMRL_AddonPreferences,
)

_register_classes, _unregister_classes = bpy.utils.register_classes_factory(CLASSES)


def register() -> None:
    _register_classes()
    bpy.types.Scene.armrl = PointerProperty(type=ARMRL_PG_scene, name="Armature RL",
                                            description="Armature RL settings and alphabet")


def unregister() -> None:
    if hasattr(bpy.types.Scene, "armrl"):
        del bpy.types.Scene.armrl
    _unregister_classes()
