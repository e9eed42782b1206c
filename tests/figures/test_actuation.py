from infantroll.figures import actuation_traces

from .helpers import assert_image


def test_actuation_traces_highlight_leg_and_torso(tables, tmp_path):
    fig = actuation_traces(tables["actuation"])
    colored = {line.get_label() for ax in fig.axes for line in ax.get_lines()
               if line.get_linewidth() > 1.5}
    assert colored == {"IL", "TR"}
    assert_image(fig, tmp_path / "fig6b")


def test_actuation_traces_without_data(tables, tmp_path):
    assert_image(actuation_traces(tables["actuation"].iloc[0:0]), tmp_path / "empty")
