from armature_rl.drawing.figures import load_figure
from armature_rl.drawing.job import learn_figures
from armature_rl.core.params import LearningParams
from armature_rl.files.records import figure_record
from armature_rl.files.report import figure_curves, learning_curves_svg, markdown_table, plain_table


def test_tables_and_curves_of_learned_figures(world4, arm4):
    results = learn_figures(world4, [load_figure("quartercircle"), load_figure("vline")],
                            LearningParams(episodes=30), 0)
    records = [figure_record(r, arm4) for r in results]
    table = plain_table(records).splitlines()
    assert table[0].split()[:3] == ["figure", "done", "max"] and len(table) == 3
    assert table[1].startswith("quartercircle") and table[1].endswith(records[0]["actions"] or "-")
    markdown = markdown_table(records).splitlines()
    assert len(markdown) == 4 and "`6606006`" in markdown[2]  # the thesis's own string beside ours
    curves = figure_curves(results)
    assert [c.name for c in curves] == ["quartercircle", "vline"]
    # One value per episode over the figure's segments (each learned once here), and where each starts.
    assert len(curves[0].returns) == len(curves[0].steps) == 3 * 30
    assert curves[0].segment_starts == [0, 30, 60]
    svg = learning_curves_svg(curves)
    assert svg.startswith("<svg") and svg.count("<polyline") == 4
    # A tick under both plots per segment start, and axis labels.
    assert svg.count("<line ") == 2 * (3 + 4) and svg.count("steps per episode") == 2


def test_a_figure_made_of_reused_segments_says_so(world4, arm4):
    from armature_rl.drawing.job import LearningJob
    from armature_rl.drawing.tasks import Task

    job = LearningJob(world4, [Task(load_figure("semicircle")), Task(load_figure("quartercircle"))],
                      LearningParams(episodes=20), 0)
    job.run()
    records = [figure_record(r, arm4) for r in job.results]
    assert records[1]["metrics"]["reused_segments"] == 3
    assert "3 of 3 reused" in markdown_table(records).splitlines()[3]
    assert "3 of 3 segments reused" in learning_curves_svg(figure_curves(job.results))


def test_a_text_has_no_grid_limit_or_optimum_and_its_tables_say_so(hi_written):
    """A text's record has neither (its pen-up reaches have no A* optimum summed): the tables said
    `optimum None` and `limit 0.00` (issue 36, 17)."""
    from armature_rl.writing.text_record import writing_record

    record = writing_record(hi_written[0])
    assert "max_grid_limit" not in record["metrics"] and record["metrics"]["optimal_steps"] is None
    header, row = plain_table([record]).splitlines()
    def cell(name: str) -> str:
        return row[header.index(name):].split()[0]

    assert cell("limit") == "-" and cell("optimum") == "-", row
    assert cell("max err") == f"{record['metrics']['max_vertex_error']:.2f}", row
    line = markdown_table([record]).splitlines()[2].split(" | ")
    assert line[7] == "n/a" and line[9] == "n/a" and "None" not in markdown_table([record])
