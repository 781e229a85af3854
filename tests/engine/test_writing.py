"""Writing words (`writing`): a text laid out on the board, refused where it is out of reach,
learned stroke by stroke with pen-up moves in front of the board between the strokes.

One short word ("HI": three strokes of H, one of I) is learned once for the session with the
`fine` preset on its 1 degree grid (conftest's `hi_written`, which test_text_record checks too);
the other runs reuse or compare with it."""

from dataclasses import replace

import numpy as np
import pytest

from armature_rl.core.actions import replay
from armature_rl.drawing.chalk import interpolated_poses
from armature_rl.common.errors import ArmatureRLError
from armature_rl.core.kinematics import reach_distances
from armature_rl.core.rig_file import load_rig
from armature_rl.writing.text_layout import TextDoesNotFit
from armature_rl.writing.text_job import REACH_TOLERANCE, TextOptions, WritingJob, plan_text, write_text

TEXT = "HI"
SEED = 0
NEAR = 1.5  # thesis units: how near the strokes the pen-down path stays (the chalk's half width is 1)
SAMPLES = 8  # per action, as the drawing metrics sample a path
BIGGER_LIFT = 16.0  # the default is 8
HOVER = 2.0  # thesis units: how near the point ``lift`` in front of the board a pen-up move comes


@pytest.fixture(scope="module")
def params(fine_params):
    return fine_params


@pytest.fixture(scope="module")
def rig(fine_rig):
    return fine_rig


@pytest.fixture(scope="module")
def world(fine_world):
    return fine_world


@pytest.fixture(scope="module")
def layout(hi_layout):
    assert hi_layout.text == TEXT
    return hi_layout


@pytest.fixture(scope="module")
def written(hi_written):
    """"HI" written with the default options: (the result, the cache it filled), the session's."""
    assert (hi_written[0].layout.text, hi_written[0].seed) == (TEXT, SEED)
    return hi_written


@pytest.fixture(scope="module")
def lifted(world, rig, params, written):
    """"HI" written with a bigger lift than the default, from a copy of the first run's cache."""
    options = TextOptions(lift=BIGGER_LIFT)
    return write_text(world, plan_text(rig, TEXT, options), params, SEED, options, dict(written[1]))


def pose_spans(result) -> list:
    """Each segment's poses: the indices of the poses its actions end at (pose 0 is the start)."""
    spans, position = [], 1
    for segment in result.segments:
        spans.append(range(position, position + len(segment.actions)))
        position += len(segment.actions)
    return spans


def poses_of(result) -> np.ndarray:
    """The poses (N+1, J) of the whole text, replayed from its start; each segment starts where the last ended."""
    state = result.start_state
    for segment in result.segments:
        assert segment.start_state == state, "a segment does not start where the last one ended"
        state = segment.end_state
    rig = result.world.rig
    poses, _ = replay(rig, rig.pose_of_state(result.start_state), result.actions)
    assert rig.state_of_pose(poses[-1]) == state
    return poses


def gaps(result) -> list:
    """The pen-up moves: lists of segment indices, one list per run of pen-up segments."""
    runs, current = [], []
    for index, pen in enumerate(result.pen):
        if pen:
            if current:
                runs.append(current)
            current = []
        else:
            current.append(index)
    if current:
        runs.append(current)
    return runs


def nearest(points: np.ndarray, to: np.ndarray) -> np.ndarray:
    """Each point's distance to the nearest of ``to`` (both (n, 2)), brute force."""
    out = np.empty(len(points))
    for begin in range(0, len(points), 512):
        block = points[begin:begin + 512]
        out[begin:begin + 512] = np.sqrt(((block[:, None] - to[None]) ** 2).sum(-1)).min(axis=1)
    return out


def sampled(result):
    """The hand along the path (SAMPLES per action, joints linear between poses), and at each
    sample whether the pen is down (both poses of its move drawing) and which letter it is in."""
    rig = result.world.rig
    poses = poses_of(result)
    pen = np.zeros(len(poses), dtype=bool)
    letters = np.zeros(len(poses), dtype=int)
    pen[0], letters[0] = result.pen[0], result.letters[0]
    for span, down, letter in zip(pose_spans(result), result.pen, result.letters):
        pen[list(span)] = down
        letters[list(span)] = letter
    hand = rig.forward_kinematics(interpolated_poses(poses, SAMPLES))
    move_down = pen[:-1] & pen[1:]
    down = np.append(np.repeat(move_down, SAMPLES), pen[-1])
    owner = np.append(np.repeat(letters[1:], SAMPLES), letters[-1])
    return hand, down, owner


# -- refused before learning -------------------------------------------------------------------
def test_text_out_of_reach_is_refused_with_the_largest_height_that_fits(rig):
    options = TextOptions(letter_height=40, centre_u=110)  # far to one side: the arm's reach ends there
    with pytest.raises(TextDoesNotFit) as error:
        plan_text(rig, TEXT, options)
    message, largest = str(error.value), error.value.largest_height
    assert message.startswith("'HI' at height 40 needs 38 x 40 units; ")
    assert "units beyond the reach of rig 'arm4': the largest height that fits is " in message
    assert message.endswith(f"is {largest:g}") and 5 < largest < 40
    # It really fits: every stroke point within the tolerance of the arm's reach ...
    layout = plan_text(rig, TEXT, replace(options, letter_height=largest))
    assert layout.height == largest
    assert reach_distances(rig, layout.points()[::8]).max() <= REACH_TOLERANCE
    # ... and a little more does not.
    with pytest.raises(TextDoesNotFit, match="the largest height that fits is"):
        plan_text(rig, TEXT, replace(options, letter_height=largest + 0.1))


def test_text_placed_where_no_height_fits_says_so(rig):
    with pytest.raises(TextDoesNotFit, match="no letter height fits there; move the text within the reach") as error:
        plan_text(rig, TEXT, TextOptions(centre_u=300))
    assert error.value.largest_height == 0


@pytest.mark.parametrize("options,message", [
    (TextOptions(letter_height=0), r"letter_height = 0 is out of range: allowed \(0, 1000\]"),
    (TextOptions(align="middle"), "align"),
    (TextOptions(lift=0), r"lift = 0 is out of range: allowed \(0, 60\]"),
    (TextOptions(letter_height=200), "wider than the maximum line width 110"),
    (TextOptions(glyphs="nope"), "nope"),
])
def test_bad_options_are_refused_by_plan_text(rig, options, message):
    with pytest.raises(ArmatureRLError, match=message):
        plan_text(rig, TEXT, options)


def test_a_rig_without_a_board_cannot_write():
    with pytest.raises(ArmatureRLError, match="has no board"):
        plan_text(load_rig("arm2"), TEXT)


@pytest.mark.parametrize("lift", [1.0, 0.5])
def test_a_lift_not_above_the_contact_distance_is_refused(world, layout, params, lift):
    pattern = rf"the pen-up lift {lift:g} must be more than the contact distance 1\b.*touch the board"
    with pytest.raises(ArmatureRLError, match=pattern):
        WritingJob(world, layout, params, SEED, lift)
    with pytest.raises(ArmatureRLError, match=pattern):
        write_text(world, layout, params, SEED, TextOptions(lift=lift))
    deeper = replace(params, contact=2.0)
    with pytest.raises(ArmatureRLError, match="the pen-up lift 2 must be more than the contact distance 2"):
        WritingJob(world, layout, deeper, SEED, 2.0)
    WritingJob(world, layout, deeper, SEED, 2.5)  # just above it: accepted


# -- the written word --------------------------------------------------------------------------
def test_every_letter_is_complete_and_drawn_along_its_strokes(written, layout, rig):
    result, _ = written
    assert result.complete and all(s.reached for s in result.segments)
    assert result.layout is layout and result.options == TextOptions().to_dict()
    assert sorted(set(result.letters)) == list(range(len(layout.letters)))
    assert result.letters == sorted(result.letters)  # letter after letter
    assert len(result.pen) == len(result.letters) == len(result.segments) == len(result.goals)
    # As many runs of pen-down segments as the text has strokes, each from its start to its end.
    pen = result.pen
    runs = [index for index in range(len(pen)) if pen[index] and (index == 0 or not pen[index - 1])]
    strokes = layout.strokes()
    assert len(runs) == len(strokes) == 4
    hand, down, owner = sampled(result)
    touching = np.abs(hand[:, 2] - rig.board_z) <= result.params.contact
    assert touching[down].mean() >= 0.99  # the pen-down path is on the board
    for number, letter in enumerate(layout.letters):
        mine = down & touching & (owner == number)
        ink = np.concatenate(letter.strokes)[:, :2]
        assert mine.any(), letter.char
        # The chalk stays near the letter's strokes, and every part of them is drawn.
        assert nearest(hand[mine, :2], ink).max() <= NEAR, letter.char
        assert nearest(ink, hand[mine, :2]).max() <= NEAR, letter.char


def test_each_stroke_is_drawn_from_its_start_to_its_end(written, layout):
    result, _ = written
    world = result.world
    groups, current = [], []
    for index, pen in enumerate(result.pen):
        if pen:
            current.append(index)
        elif current:
            groups.append(current)
            current = []
    if current:
        groups.append(current)
    for group, stroke in zip(groups, layout.strokes()):
        first = result.start_state if group[0] == 0 else result.segments[group[0]].start_state
        begin = np.asarray(world.hand(first))[:2]
        end = np.asarray(world.hand(result.segments[group[-1]].end_state))[:2]
        assert np.linalg.norm(begin - stroke[0, :2]) <= NEAR
        assert np.linalg.norm(end - stroke[-1, :2]) <= NEAR


def test_pen_up_moves_leave_the_board_by_the_lift(written, rig):
    result, _ = written
    lift, board_z = TextOptions().lift, rig.board_z
    runs = gaps(result)
    assert len(runs) == 4  # between the four strokes, and off the board after the last
    assert runs[-1][-1] == len(result.segments) - 1
    for number, run in enumerate(runs):
        last_gap = number == len(runs) - 1
        travel = run if last_gap else run[:-1]  # each gap but the last ends with its landing
        for index in travel:
            goal = np.asarray(result.goals[index])
            assert goal[2] == pytest.approx(board_z - lift)
            end = np.asarray(result.world.hand(result.segments[index].end_state))
            assert np.linalg.norm(end - goal) <= HOVER + 1e-9
        if not last_gap:  # the landing: onto the next stroke's first pose, on the board
            landing = result.segments[run[-1]]
            assert abs(result.goals[run[-1]][2] - board_z) <= result.params.contact
            assert landing.end_state == result.segments[run[-1] + 1].start_state
        # The hand goes at least lift - HOVER in front of the board in every gap.
        clearance = max(board_z - result.world.hand(result.segments[i].end_state)[2] for i in run)
        assert clearance >= lift - HOVER, (number, clearance)


def test_a_bigger_lift_goes_farther_from_the_board(written, lifted, rig):
    result, _ = written
    assert lifted.complete
    lift = lifted.options["lift"]
    assert lift == BIGGER_LIFT > TextOptions().lift

    def clearances(r):
        hand, _, _ = sampled(r)
        spans = pose_spans(r)
        return [max(rig.board_z - hand[k * SAMPLES, 2] for i in run for k in spans[i]) for run in gaps(r)]

    low, high = clearances(result), clearances(lifted)
    assert len(low) == len(high) == 4
    assert min(high) >= lift - HOVER
    assert all(h > l + 2 for h, l in zip(high, low)), (low, high)
    # The strokes are the same: from a cache of the first run, only the pen-up moves are learned again.
    assert lifted.reused == sum(lifted.pen)
    strokes = [s.actions for s, p in zip(result.segments, result.pen) if p]
    assert [s.actions for s, p in zip(lifted.segments, lifted.pen) if p] == strokes


def test_no_stray_chalk_and_never_into_the_board(written, layout, rig):
    result, _ = written
    hand, down, _ = sampled(result)
    offset = hand[:, 2] - rig.board_z
    contact = result.params.contact
    assert offset.max() <= contact + 1e-9  # never deeper into the board than the contact distance
    lifted = ~down & (np.abs(offset) <= contact)  # pen up, yet touching: only lifting off and landing
    assert lifted.sum() < 0.2 * (~down).sum()
    # There are such poses (the landings end on the board) and every one is near a stroke.
    assert lifted.any() and nearest(hand[lifted, :2], layout.points()[:, :2]).max() <= NEAR
    # Most of every pen-up move is well off the board.
    assert np.median(offset[~down]) < -contact


def test_the_same_text_again_with_the_cache_learns_nothing(written, world, layout, params):
    result, cache = written
    assert result.reused == 0
    known = dict(cache)
    again = write_text(world, layout, params, SEED, TextOptions(), cache)
    assert again.reused == len(again.segments) == len(result.segments)
    assert again.actions == result.actions and again.pen == result.pen and again.letters == result.letters
    assert cache.keys() == known.keys()  # nothing new learned


def test_the_job_advances_in_slices_to_the_same_result(world, layout, params, written):
    job = WritingJob(world, layout, params, SEED, TextOptions().lift)
    # Every point where advance() may end a slice, counted (no clock): after every episode, and most
    # segments are learned episode by episode; the progress moves within segments, never back.
    seen = [job.progress for _ in job._generator]
    assert job.advance(1.0) and job.progress == 1.0  # the generator is spent: the job ends at once
    assert len(seen) >= job.params.episodes * job.total_segments // 4 and seen == sorted(seen)
    assert len(set(seen)) > 2 * job.total_segments
    assert job.started == ["H (letter 1 of 2)", "I (letter 2 of 2)"]
    assert job.results == [job.result]
    assert job.result.actions == written[0].actions  # the same seed, the same strings
    assert job.result.pen == written[0].pen


def test_the_hand_ends_off_the_board_below_the_text(written, layout, rig):
    result, _ = written
    end = np.asarray(result.world.hand(result.segments[-1].end_state))
    assert not result.pen[-1]
    assert rig.board_z - end[2] >= TextOptions().lift - HOVER  # pen up, in front of the board
    # Well below the lowest ink (not just off the last stroke's end): the arm does not hide the text.
    assert end[1] < layout.points()[:, 1].min() - 0.5 * layout.height


@pytest.mark.parametrize("text, lift", [("I\nI", 8.0), ("HI", 16.0)])
def test_two_lines_and_a_high_lift_are_completed_to_the_rest_below_the_text(world, rig, params, text, lift):
    """The last pen-up move (to below the text) keeps the arm's configuration: it once failed on these."""
    options = TextOptions(lift=lift)
    result = write_text(world, plan_text(rig, text, options), params, SEED, options)
    assert result.complete and not result.pen[-1]


@pytest.mark.parametrize("text, width", [("0", None), ("hello world", None), ("g", None), ("YELLOW", 150.0),
                                         ("NEW", 150.0)])
def test_off_the_showcase_a_digit_and_lower_case_are_written_complete(world, params, text, width):
    """A "0" alone in front of the shoulder needs the coarse pass learned again in another
    configuration (its first one holds shRoll at its limit, 7 units off the figure); "hello world"'s
    "o" is a closed stroke that once started at its own end, a loop away from its second vertex; a
    "g" passes its bowl's left side twice, and its first pass strands at shPitch's limit in the
    second pass's configuration unless the stroke is learned again in sections (`fine.Sections`);
    "YELLOW"'s W misses two vertices in its sections too, and completes around a reference solved
    again from the pose where its hand is (`LearningJob._resolved_corridor`), on a line of 150 units
    (as the benchmark's words are written); "NEW"'s W drew 1.54 from its strokes where a move between
    two poses of the corridor cut across the inside of a corner (`fine.cut_chords`)."""
    from armature_rl.writing.text_record import writing_record

    options = TextOptions() if width is None else TextOptions(max_width=width)
    record = writing_record(write_text(world, plan_text(world.rig, text, options), params, SEED, options))
    drawing = record["metrics"]["drawing"]
    assert record["metrics"]["complete"] and not drawing["stray_chalk"]
    assert drawing["path_to_figure_max"] <= NEAR and drawing["figure_to_path_max"] <= NEAR
    assert drawing["contact_share"] >= 0.95


def test_a_text_is_complete_when_its_strokes_and_landings_are_reached(written):
    """A pen-up move's waypoints in front of the board only guide the hand: one missed leaves the text
    complete; a stroke's or a landing's segment missed does not."""
    result = replace(written[0], segments=list(written[0].segments), required=list(written[0].required))
    assert result.complete and result.required.count(False) > 0
    travel = result.required.index(False)
    stroke = result.pen.index(True)
    landing = next(k for k in range(1, len(result.pen)) if result.pen[k] is False and result.required[k]
                   and result.pen[k + 1])
    for index, stays in ((travel, True), (stroke, False), (landing, False)):
        missed = list(written[0].segments)
        missed[index] = replace(missed[index], reached=False)
        assert replace(result, segments=missed).complete is stays, index


def test_text_options_has_a_field_per_text_spec_then_the_glyph_set():
    from dataclasses import fields

    from armature_rl.writing.text_job import TEXT_SPECS

    assert [f.name for f in fields(TextOptions)] == [s.name for s in TEXT_SPECS] + ["glyphs"]
    assert [getattr(TextOptions(), s.name) for s in TEXT_SPECS] == [s.default for s in TEXT_SPECS]


@pytest.mark.parametrize("text, height, centre", [
    ("THE QUICK BROWN FOX JUMPS OVER THE LAZY DOG AND KEEPS RUNNING ACROSS THE WIDE GREEN FIELD", 20, (0, -30)),
    ("HELLO", 33, (90, -30)),  # wider than the line at 33, and the height that fits the line is out of reach
    ("AXIS", 25, (90, -30)),  # large letters are checked every tenth of their height: the suggestion too
])
def test_the_suggested_letter_height_fits_the_first_time(rig, text, height, centre):
    """A refusal's letter height passes every check before learning (issue 36, 15: a paragraph was told
    18.9 for its line, then 12.2 for the reach; 'AXIS' at 25 was told 21.9, which its own check refused)."""
    options = TextOptions(letter_height=height, centre_u=centre[0], centre_v=centre[1])
    with pytest.raises(TextDoesNotFit) as error:
        plan_text(rig, text, options)
    largest = error.value.largest_height
    assert largest > 0 and f"{largest:g}" in str(error.value)
    assert plan_text(rig, text, replace(options, letter_height=largest)).height == largest
