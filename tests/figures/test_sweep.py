from infantroll.figures import hyperparameter_sweep, save_paper_figures

from .helpers import assert_image


def test_hyperparameter_sweep_highlights_selected_values(tables, tmp_path):
    fig = hyperparameter_sweep(tables["sweep"], tables["learning_curves"])
    thick = [line for ax in fig.axes for line in ax.get_lines() if line.get_linewidth() == 2]
    assert len(thick) == 2  # the selected alpha and learning rate
    assert_image(fig, tmp_path / "fig7")


def test_every_paper_figure_is_written(tables, tmp_path):
    written = save_paper_figures(tables, tmp_path)
    assert len(written) == 9
    assert all(p.stat().st_size > 0 for paths in written.values() for p in paths)
