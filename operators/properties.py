"""The add-on's state: `Scene.armrl` (settings, training status, the learned
alphabet) and the add-on preferences.

The alphabet lives in the scene, so it is saved in the .blend file and is
part of undo.  Each item keeps the engine's whole record as JSON
(`record_json`); the other fields are copies for the list and for sorting.
"""

from __future__ import annotations

import json
import zlib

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

from ..armature_rl import figures as engine_figures
from ..armature_rl import rig as engine_rig
from ..armature_rl.errors import ArmatureRLError
from ..armature_rl.learning import LearningParams, load_params
from .scene import is_rig_object

# The extension's own module name (``bl_ext.<repo>.armature_rl`` once
# installed): preferences and the user folder are keyed by it.
ADDON_PACKAGE = __package__.rpartition(".")[0]

# The panel starts at the `tuned` preset, the one that completes every figure.
DEFAULTS = load_params("tuned")
Q_INITS = (
    ('zero', "Zero", "Q starts at 0 everywhere (the usual reading of Fig. 3.2's 'arbitrarily')"),
    ('distance', "Distance", "A state's Q starts at -d / (1 - gamma), the return of staying put "
     "(potential-based shaping)"),
)
# Listed first: the thesis's drawing arm and the figure of its sec. 6.3.3.
DEFAULT_RIGS = ("arm4",)
DEFAULT_FIGURE = "quartercircle"


# -- user presets -------------------------------------------------------------
def user_preset_folder(create: bool = False) -> str | None:
    """The extension's user folder for presets (rigs/, figures/, learning/).

    None when the add-on runs outside an extension repository (for example a
    plain import), where Blender has no user folder for it.
    """
    try:
        return bpy.utils.extension_path_user(ADDON_PACKAGE, path="presets", create=create)
    except (ValueError, RuntimeError, TypeError):
        return None


def preset_folders() -> list[str]:
    """Extra preset folders for the engine's loaders, searched before the shipped ones."""
    folder = user_preset_folder(create=False)
    return [folder] if folder else []


def addon_preferences(context: bpy.types.Context | None = None) -> bpy.types.AddonPreferences | None:
    """This add-on's preferences, or None when it is registered without being enabled."""
    context = context or bpy.context
    addon = context.preferences.addons.get(ADDON_PACKAGE)
    return addon.preferences if addon is not None else None


# -- dynamic enum items -----------------------------------------------------------
# Blender keeps only pointers to the strings of dynamic enum items: the lists
# must stay referenced from Python, hence the module-level caches.
_rig_items_cache: list = []
_figure_items_cache: list = []


def _enum_number(name: str) -> int:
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
    _rig_items_cache = [(n, n, f"Rig preset {n!r} (presets/rigs/{n}.json)", _enum_number(n))
                        for n in names] or [("NONE", "No rig presets", "No rig preset was found", 0)]
    return _rig_items_cache


def figure_items(self, context) -> list[tuple[str, str, str, int]]:
    global _figure_items_cache
    names = _preset_names(engine_figures.figure_names, engine_figures.THESIS_FIGURES)
    _figure_items_cache = [(n, n, f"Figure preset {n!r} (presets/figures/{n}.json)", _enum_number(n))
                           for n in names] or [("NONE", "No figure presets", "No figure preset was found", 0)]
    return _figure_items_cache


def _poll_rig_object(self, obj) -> bool:
    return is_rig_object(obj)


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

    def record(self) -> dict:
        """The engine record (a fresh dict every call), under the item's current name.

        The list lets the user rename an item (double-click); the stored JSON
        keeps the name it was learned under, so the name is put in here:
        bake, preview and export always see the figure as it is named now.
        """
        record = json.loads(self.record_json)
        figure = record.get("figure") if isinstance(record, dict) else None
        if isinstance(figure, dict) and figure.get("name") != self.name:
            figure["name"] = self.name
            if isinstance(figure.get("definition"), dict) and "name" in figure["definition"]:
                figure["definition"]["name"] = self.name
        return record


TASKS = (
    ('FIGURE', "Figure", "Learn one figure of the alphabet, segment by segment", 'CURVE_BEZCURVE', 0),
    ('ALPHABET', "Whole Alphabet", "Learn every figure preset, one after the other", 'LINENUMBERS_ON', 1),
    ('CURSOR', "Reach 3D Cursor", "Move the hand from the current pose to the 3D cursor "
                                  "(the thesis's own task, sec. 5.3)", 'PIVOT_CURSOR', 2),
    ('EMPTY', "Reach Empty", "Move the hand from the current pose to an Empty object", 'EMPTY_AXIS', 3),
)

SOLVERS = (
    ('qlearning', "Q-Learning", "Tabular one-step Q-learning, as in the thesis (Fig. 3.2)"),
    ('planner', "Planner (exact, not learned)",
     "Breadth-first search for the fewest actions on the same grid: exact, nothing is learned"),
)

INTERPOLATIONS = (
    ('CONSTANT', "Constant", "Jump from pose to pose, like the grid the arm learned on"),
    ('LINEAR', "Linear", "Move at constant speed between the poses"),
    ('BEZIER', "Bezier", "Ease in and out of every pose"),
)


class ARMRL_PG_scene(bpy.types.PropertyGroup):
    """Armature RL settings and alphabet of one scene (`scene.armrl`)."""

    rig_preset: EnumProperty(
        name="Rig Preset",
        description="Which arm Create Rig builds: arm4 (thesis ch. 5, draws on the board) "
                    "or arm2 (ch. 4, reach tasks only)",
        items=rig_items,
        default=_enum_number(DEFAULT_RIGS[0]),
    )
    armature: PointerProperty(
        name="Rig",
        description="The Armature RL rig that learns, is posed and gets the keyframes",
        type=bpy.types.Object,
        poll=_poll_rig_object,
    )
    task: EnumProperty(
        name="Task",
        description="What Train learns",
        items=TASKS,
        default='FIGURE',
    )
    figure: EnumProperty(
        name="Figure",
        description="The figure of the alphabet to learn",
        items=figure_items,
        default=_enum_number(DEFAULT_FIGURE),
    )
    target: PointerProperty(
        name="Target",
        description="The Empty whose location the hand learns to reach",
        type=bpy.types.Object,
        poll=_poll_empty,
    )
    alpha: FloatProperty(
        name="Alpha",
        description="Learning rate: how far each update moves Q towards its target, in (0, 1]",
        default=DEFAULTS.alpha, min=1e-6, max=1.0, soft_min=0.01, step=5, precision=3,
    )
    gamma: FloatProperty(
        name="Gamma",
        description="Discount factor of future rewards, in [0, 1]",
        default=DEFAULTS.gamma, min=0.0, max=1.0, step=5, precision=3,
    )
    episodes: IntProperty(
        name="Episodes",
        description="Learning episodes per segment (epsilon falls linearly from 1 to 0 over them)",
        default=DEFAULTS.episodes, min=1, max=1_000_000, soft_max=5000,
    )
    seed: IntProperty(
        name="Seed",
        description="Seed of the random numbers: the same seed and settings learn the same string",
        default=0, min=0,
    )
    tolerance: FloatProperty(
        name="Tolerance",
        description="A vertex counts as reached when the hand is this close (thesis units)",
        default=DEFAULTS.tolerance, min=0.0, soft_max=50.0, precision=2,
    )
    step_cap: IntProperty(
        name="Step Cap",
        description="Most actions in one episode, and in the learned string of one segment",
        default=DEFAULTS.step_cap, min=1, max=100_000, soft_max=500,
    )
    goal_reward: FloatProperty(
        name="Goal Reward",
        description="Extra reward for reaching the goal (0 in the thesis)",
        default=DEFAULTS.goal_reward, soft_min=0.0, soft_max=1000.0,
    )
    restarts: IntProperty(
        name="Restarts",
        description="Retries of an unreached segment with fresh random numbers (0 in the thesis)",
        default=DEFAULTS.restarts, min=0, max=100,
    )
    backtracks: IntProperty(
        name="Backtracks",
        description="When a segment is not reached, learn the segments before it again with new random "
                    "numbers, up to this many times per figure (0 in the thesis)",
        default=DEFAULTS.backtracks, min=0, max=100,
    )
    q_init: EnumProperty(
        name="Initial Q",
        description="How Q(s, a) starts before learning (Fig. 3.2 leaves it arbitrary)",
        items=Q_INITS,
        default=DEFAULTS.q_init,
    )
    use_slack: BoolProperty(
        name="Limit Goal to Grid",
        description="Shrink the goal region to within Slack of the nearest grid pose (never beyond the "
                    "tolerance)",
        default=DEFAULTS.slack is not None,
    )
    slack: FloatProperty(
        name="Slack",
        description="How far beyond the nearest grid pose's hand a vertex still counts as reached "
                    "(thesis units)",
        default=DEFAULTS.slack if DEFAULTS.slack is not None else 2.0, min=0.0, soft_max=20.0, precision=2,
    )
    solver: EnumProperty(
        name="Solver",
        description="How the action strings are found",
        items=SOLVERS,
        default=DEFAULTS.solver,
    )
    frames_per_action: IntProperty(
        name="Frames per Action",
        description="Frames between two poses of the baked animation",
        default=6, min=1, max=1000, soft_max=60,
    )
    interpolation: EnumProperty(
        name="Interpolation",
        description="Interpolation of the baked keyframes",
        items=INTERPOLATIONS,
        default='LINEAR',
    )
    start_frame: IntProperty(
        name="Start Frame",
        description="Frame of the first baked pose",
        default=1, min=0,
    )
    gap_frames: IntProperty(
        name="Gap",
        description="Frames between two figures when baking the whole alphabet",
        default=12, min=0, soft_max=240,
    )
    build_traces: BoolProperty(
        name="Traces",
        description="Also build a growing chalk trace of the hand for every baked figure",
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
    is_training: BoolProperty(
        name="Training",
        description="A training is running in this scene",
        default=False,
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

    def active_item(self) -> ARMRL_PG_figure | None:
        if 0 <= self.alphabet_index < len(self.alphabet):
            return self.alphabet[self.alphabet_index]
        return None

    def learning_params(self) -> LearningParams:
        """The panel's learning settings, checked by the engine."""
        return LearningParams(
            alpha=float(self.alpha), gamma=float(self.gamma), episodes=int(self.episodes),
            tolerance=float(self.tolerance), step_cap=int(self.step_cap),
            goal_reward=float(self.goal_reward), restarts=int(self.restarts), solver=str(self.solver),
            q_init=str(self.q_init), slack=float(self.slack) if self.use_slack else None,
            backtracks=int(self.backtracks),
        ).validate()

    def apply_params(self, params: LearningParams) -> None:
        self.alpha = params.alpha
        self.gamma = params.gamma
        self.episodes = params.episodes
        self.tolerance = params.tolerance
        self.step_cap = params.step_cap
        self.goal_reward = params.goal_reward
        self.restarts = params.restarts
        self.solver = params.solver
        self.q_init = params.q_init
        self.backtracks = params.backtracks
        self.use_slack = params.slack is not None
        if params.slack is not None:
            self.slack = params.slack


class ARMRL_AddonPreferences(bpy.types.AddonPreferences):
    bl_idname = ADDON_PACKAGE

    frames_per_action: IntProperty(
        name="Default Frames per Action",
        description="Frames per action given to a scene when its first Armature RL rig is created",
        default=6, min=1, max=1000, soft_max=60,
    )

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
