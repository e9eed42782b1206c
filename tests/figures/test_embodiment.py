from infantroll.analysis.conditions import grid_shares
from infantroll.figures import cross_embodiment

from .helpers import assert_image


def test_grid_shares_cover_every_embodiment_of_every_training_age(tables):
    shares = grid_shares(tables["grid"])
    assert len(shares) == 4 * 16
    assert shares["n_models"].eq(3).all()
    assert shares["share_successful_models"].between(0, 1).all()


def test_cross_embodiment_heatmaps(tables, tmp_path):
    fig = cross_embodiment(tables["grid"])
    assert len([ax for ax in fig.axes if ax.get_title()]) == 4
    assert_image(fig, tmp_path / "fig3")


def test_cross_embodiment_without_grid_runs(tables, tmp_path):
    assert_image(cross_embodiment(tables["grid"].iloc[0:0]), tmp_path / "empty")
