"""The learning parameters and their metadata: the one source of every range.

`PARAM_SPECS` describes each field of `LearningParams` (label, help, default,
hard range, soft range, precision, choices, command-line option), in the
order the panel shows them.  `LearningParams.validate`, the command line's
options and the panel's properties are all made from it, so a parameter
has one range everywhere and adding one is one edit here.

Floats are rounded to their spec's precision before learning: Blender
stores 0.9 as 0.8999999761581421, and learning with that value would give
other strings than the command line's 0.9.
"""

from __future__ import annotations

import numbers
from dataclasses import asdict, dataclass, fields, replace
from typing import Callable, Iterable

from ..common.errors import ArmatureRLError
from ..common.presets import load_preset, preset_names
from ..common.values import is_real

KINDS = ("float", "int", "choice", "optional_float", "text")
TEXT_LIMIT = 63  # characters: the longest name Blender gives a bone or an object


@dataclass(frozen=True)
class ParamSpec:
    """One parameter: what it means, its range and how it is shown and typed."""

    name: str
    label: str
    help: str
    kind: str  # one of KINDS; "optional_float" is a float or None (off)
    default: object  # the thesis's value
    minimum: float | None = None  # hard range, inclusive unless `exclusive_minimum`
    maximum: float | None = None
    soft_minimum: float | None = None  # the panel's slider range, inside the hard one
    soft_maximum: float | None = None
    precision: int | None = None  # decimals a float is rounded to before learning
    choices: tuple[tuple[str, str, str], ...] = ()  # (value, label, help)
    cli: str = ""  # the command-line option
    exclusive_minimum: bool = False

    @property
    def allowed(self) -> str:
        """The range as the messages and the option help write it."""
        if self.kind == "text":
            return f"a name of at most {TEXT_LIMIT} characters, or empty (none)"
        if self.kind == "choice":
            values = [repr(value) for value, _, _ in self.choices]
            return " or ".join([", ".join(values[:-1]), values[-1]] if len(values) > 1 else values)
        low, high = _text(self.minimum), _text(self.maximum)
        if self.kind == "int":
            return f"a whole number from {low} to {high}"
        interval = f"{'(' if self.exclusive_minimum else '['}{low}, {high}]"
        return interval + (", or none (null in JSON)" if self.kind == "optional_float" else "")

    def check(self, value: object) -> object:
        """The value, rounded (floats) or made an int (whole numbers); a value
        of the wrong type or out of range raises `ArmatureRLError`."""
        if self.kind == "text":
            if not isinstance(value, str) or len(value) > TEXT_LIMIT:
                self._refuse(value)
            return value.strip()
        if self.kind == "choice":
            if value not in [choice for choice, _, _ in self.choices]:
                self._refuse(value)
            return value
        if value is None and self.kind == "optional_float":
            return None
        if not is_real(value):
            raise ArmatureRLError(f"{self.name} must be a number, got {value!r:.40}")
        if self.kind == "int" and int(value) != value:
            self._refuse(value)
        checked = int(value) if self.kind == "int" else self.rounded(value)
        below = checked <= self.minimum if self.exclusive_minimum else checked < self.minimum
        if below or checked > self.maximum:
            self._refuse(value)
        return checked

    def rounded(self, value: object) -> object:
        """A float rounded to `precision` decimals; anything else unchanged."""
        if self.precision is None or not is_real(value) or isinstance(value, numbers.Integral):
            return value
        return round(float(value), self.precision) + 0.0  # + 0.0: no negative zero

    def _refuse(self, value: object) -> None:
        raise ArmatureRLError(f"{self.name} = {value!r:.40} is out of range: allowed {self.allowed}")


def _text(number: float | None) -> str:
    if isinstance(number, float) and number.is_integer():
        return str(int(number))
    return str(number)


PARAM_SPECS: tuple[ParamSpec, ...] = (
    ParamSpec("solver", "Solver", "how the action strings are found", "choice", "qlearning",
              choices=(("qlearning", "Q-Learning", "tabular one-step Q-learning, as in the thesis (Fig. 3.2)"),
                       ("planner", "Planner (exact, not learned)",
                        "breadth-first search for the fewest actions on the same grid: exact, nothing is "
                        "learned")),
              cli="--solver"),
    ParamSpec("alpha", "Alpha", "learning rate: how far each update moves Q towards its target", "float", 0.5,
              0.0, 1.0, soft_minimum=0.01, precision=4, cli="--alpha", exclusive_minimum=True),
    ParamSpec("gamma", "Gamma", "discount factor of future rewards", "float", 0.5, 0.0, 1.0,
              precision=4, cli="--gamma"),
    ParamSpec("episodes", "Episodes",
              "learning episodes per segment (epsilon falls linearly from 1 to 0 over them)", "int", 200,
              1, 1_000_000, soft_maximum=5000, cli="--episodes"),
    ParamSpec("goal_reward", "Goal Reward", "extra reward for reaching the goal (0 in the thesis)", "float",
              0.0, -1e6, 1e6, soft_minimum=0.0, soft_maximum=1000.0, precision=4, cli="--goal-reward"),
    ParamSpec("restarts", "Restarts",
              "retries of an unreached segment with fresh random numbers (0 in the thesis)", "int", 0, 0, 100,
              cli="--restarts"),
    ParamSpec("backtracks", "Backtracks",
              "times per figure the segments before an unreached one are learned again with new random "
              "numbers (0 in the thesis)", "int", 0, 0, 100, cli="--backtracks"),
    ParamSpec("second_way", "Second Way",
              "what a segment still unreached after its restarts tries before it is given up (direct method)",
              "choice", "none",
              choices=(("none", "None", "the segment is given up, as in the thesis"),
                       ("corridor", "Reach Corridor",
                        "learned again in a corridor: the grid poses within a few steps per joint of the joint "
                        "path by which IK puts the hand on the goal, with a posture term in the reward")),
              cli="--second-way"),
    # Fig. 3.2 says "Initialize Q(s, a) arbitrarily".  "zero" is the usual
    # reading; "distance" starts a state's row at -d(s) / (1 - gamma), the
    # return of staying where it is, which equals potential-based shaping
    # (Wiewiora 2003) and keeps the learner from chasing every untried pair.
    ParamSpec("q_init", "Initial Q", "how Q(s, a) starts before learning (Fig. 3.2 leaves it arbitrary)",
              "choice", "zero",
              choices=(("zero", "Zero", "Q starts at 0 everywhere (the usual reading of Fig. 3.2's "
                                        "'arbitrarily')"),
                       ("distance", "Distance", "a state's Q starts at -d / (1 - gamma), the return of "
                                                "staying put (potential-based shaping)")),
              cli="--q-init"),
    ParamSpec("slack", "Slack",
              "shrink the goal region to within this distance of the nearest grid pose's hand, never beyond "
              "the tolerance (thesis units; none: the tolerance alone)", "optional_float", None, 0.0, 1000.0,
              soft_maximum=20.0, precision=4, cli="--slack"),
    ParamSpec("tolerance", "Tolerance", "a vertex counts as reached when the hand is this close (thesis units)",
              "float", 5.0, 0.0, 1000.0, soft_maximum=50.0, precision=4, cli="--tolerance"),
    ParamSpec("step_cap", "Step Cap", "most actions in one episode, and in the learned string of one segment",
              "int", 60, 1, 100_000, soft_maximum=500, cli="--step-cap"),
    ParamSpec("vertex_spacing", "Vertex Spacing",
              "a vertex about every this many units along each figure, chained as in sec. 6.2 (thesis units; "
              "none: the figure's own vertices, 13, 7, 4 and 5 in the thesis)", "optional_float", None, 0.25,
              1000.0, soft_maximum=50.0, precision=4, cli="--vertex-spacing"),
    ParamSpec("grid_step", "Grid Step",
              "the joint grid's step in degrees for every joint (none: the rig preset's, 10 for the thesis's arms)",
              "optional_float", None, 0.25, 90.0, soft_maximum=30.0, precision=4, cli="--step"),
    ParamSpec("contact", "Contact Distance",
              "the tip draws where it is this close to the board plane (thesis units; 1 is 5 mm at the presets' "
              "scale)", "float", 1.0, 0.01, 100.0, soft_maximum=10.0, precision=4, cli="--contact"),
    ParamSpec("method", "Method", "where the segments are learned", "choice", "direct",
              choices=(("direct", "Direct", "each segment on the whole joint grid, as in the thesis"),
                       ("corridor", "Coarse to Fine",
                        "the figure learned first on the coarse grid; then each segment on this grid inside a "
                        "corridor around that solution, the tip within the contact distance of the board")),
              cli="--method"),
    ParamSpec("coarse_preset", "Coarse Preset", "the learning preset of the coarse pass (corridor method)",
              "choice", "tuned",
              choices=(("tuned", "Tuned", "the tuned preset"), ("thesis", "Thesis", "the thesis preset")),
              cli="--coarse-preset"),
    ParamSpec("coarse_step", "Coarse Step", "the coarse pass's grid step in degrees (corridor method)", "float",
              10.0, 0.25, 90.0, soft_maximum=30.0, precision=4, cli="--coarse-step"),
    ParamSpec("corridor_width", "Corridor Width",
              "grid steps per joint on each side of the reference path that the corridor holds (corridor method)",
              "int", 2, 1, 10, cli="--corridor-width"),
    ParamSpec("corridor_tube", "Corridor Tube",
              "the corridor holds poses whose tip is within this of the figure in the board plane (thesis "
              "units; corridor method)", "float", 1.2, 0.01, 100.0, soft_maximum=10.0, precision=4,
              cli="--corridor-tube"),
    ParamSpec("posture_weight", "Posture Weight",
              "reward term: minus this times the degrees (summed over joints) of the pose from the goal "
              "vertex's reference pose (0 in the thesis; corridor method)", "float", 0.0, 0.0, 1000.0,
              soft_maximum=10.0, precision=4, cli="--posture-weight"),
)

# Seeds are stored in Blender's 32-bit integer properties (the panel's Seed).
SEED_SPEC = ParamSpec("seed", "Seed",
                      "seed of the random numbers: the same seed and settings learn the same string", "int", 0,
                      0, 2**31 - 1, cli="--seed")

_BY_NAME = {s.name: s for s in PARAM_SPECS}
# A spec's kind -> its field's type (as the annotations of this module write it).
_FIELD_TYPES = {"float": "float", "int": "int", "choice": "str", "optional_float": "float | None", "text": "str"}


def spec_fields(specs: Iterable[ParamSpec]) -> Callable[[type], type]:
    """A class decorator: the class made a frozen dataclass with a field per spec first, in the specs'
    order, typed by its kind and defaulting to the spec's default, then the class's own fields (which
    need defaults too); the specs then say a setting's name, type and default once."""
    specs = tuple(specs)

    def make(cls: type) -> type:
        own = dict(cls.__dict__.get("__annotations__", {}))
        cls.__annotations__ = {s.name: _FIELD_TYPES[s.kind] for s in specs} | own
        for s in specs:
            setattr(cls, s.name, s.default)
        return dataclass(frozen=True)(cls)

    return make


def spec(name: str) -> ParamSpec:
    """The spec of a learning parameter by its field name."""
    try:
        return _BY_NAME[name]
    except KeyError:
        raise ArmatureRLError(f"unknown learning parameter {name!r}; known: {', '.join(sorted(_BY_NAME))}") \
            from None


@dataclass(frozen=True)
class LearningParams:
    """The settings of one learning run; the defaults are the thesis's, from PARAM_SPECS."""

    alpha: float = _BY_NAME["alpha"].default
    gamma: float = _BY_NAME["gamma"].default
    episodes: int = _BY_NAME["episodes"].default
    tolerance: float = _BY_NAME["tolerance"].default
    step_cap: int = _BY_NAME["step_cap"].default
    goal_reward: float = _BY_NAME["goal_reward"].default
    restarts: int = _BY_NAME["restarts"].default
    solver: str = _BY_NAME["solver"].default
    q_init: str = _BY_NAME["q_init"].default
    # The goal region is the hand within `tolerance` of the goal; with a
    # slack it shrinks to within (grid limit + slack) where that is closer,
    # the grid limit being the nearest any grid pose comes to the goal.
    slack: float | None = _BY_NAME["slack"].default
    # A figure's segment not reached makes the one before it learn again
    # with new seeds (it may end elsewhere), up to this many times per figure.
    backtracks: int = _BY_NAME["backtracks"].default
    # A segment still unreached after its restarts may be learned once more in a corridor around the
    # joint path IK reaches its goal by (`segments`), before it is given up or backtracked over.
    second_way: str = _BY_NAME["second_way"].default
    vertex_spacing: float | None = _BY_NAME["vertex_spacing"].default
    grid_step: float | None = _BY_NAME["grid_step"].default
    contact: float = _BY_NAME["contact"].default
    method: str = _BY_NAME["method"].default
    coarse_preset: str = _BY_NAME["coarse_preset"].default
    coarse_step: float = _BY_NAME["coarse_step"].default
    corridor_width: int = _BY_NAME["corridor_width"].default
    corridor_tube: float = _BY_NAME["corridor_tube"].default
    posture_weight: float = _BY_NAME["posture_weight"].default

    def validate(self) -> "LearningParams":
        """These parameters checked against their specs (in panel order, so the
        first bad one is named), floats rounded and whole numbers made ints."""
        return replace(self, **{s.name: s.check(getattr(self, s.name)) for s in PARAM_SPECS})

    def rounded(self) -> "LearningParams":
        """Floats rounded to their spec's precision (what learning uses)."""
        return replace(self, **{s.name: s.rounded(getattr(self, s.name)) for s in PARAM_SPECS})

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict) -> "LearningParams":
        """Validated parameters from a JSON object (a preset may add name and description)."""
        if not isinstance(data, dict):
            raise ArmatureRLError("learning parameters must be a JSON object")
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(data) - known - {"name", "description"})
        if unknown:
            raise ArmatureRLError(
                f"unknown learning parameter(s) {', '.join(unknown)}; known: {', '.join(sorted(known))}"
            )
        return cls(**{k: v for k, v in data.items() if k in known}).validate()

    def budget_transitions(self) -> int:
        """Upper bound of transitions one segment may take (for time estimates)."""
        return self.episodes * self.step_cap * (self.restarts + 1)


def load_params(name: str, extra: Iterable = ()) -> LearningParams:
    """A learning preset by name (``thesis``, ``tuned``, or one in ``extra`` folders)."""
    return LearningParams.from_dict(load_preset("learning", name, extra))


def params_names(extra: Iterable = ()) -> list[str]:
    return preset_names("learning", extra)
