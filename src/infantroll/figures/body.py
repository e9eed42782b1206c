"""The body against the WHO growth standards and its strength milestones."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from matplotlib.figure import Figure

from infantroll.body.validate import MIMO_V2_MILESTONES, GrowthRow
from infantroll.figures.style import new_figure


def growth_chart(rows: Sequence[GrowthRow], first: Mapping[str, float | None]) -> Figure:
    """(a) mass and (b) length by age against the WHO 2006 medians; milestones marked."""
    fig = new_figure(6.4, 2.8)
    ax_m, ax_l = fig.subplots(1, 2)
    ages = [r.age for r in rows]
    for ax, ours, boys, girls, label in (
            (ax_m, [r.mass_kg for r in rows], [r.who_mass_boys for r in rows],
             [r.who_mass_girls for r in rows], "total mass (kg)"),
            (ax_l, [100 * r.length_m for r in rows], [100 * r.who_length_boys for r in rows],
             [100 * r.who_length_girls for r in rows], "length (cm)")):
        ax.plot(ages, ours, "o-", color="k", label="infantroll body")
        ax.plot(ages, boys, "--", color="tab:blue", label="WHO 2006 median, boys")
        ax.plot(ages, girls, ":", color="tab:red", label="WHO 2006 median, girls")
        ax.set(xlabel="age (months)", ylabel=label)
    for name, style in (("head lift", "tab:green"), ("leg lift", "tab:purple")):
        if first.get(name) is not None:
            ax_m.axvline(first[name], color=style, lw=1, label=f"{name} (this body)")
        ax_m.axvline(MIMO_V2_MILESTONES[name], color=style, lw=1, ls="-.",
                     label=f"{name} (MIMo v2)")
    ax_m.legend(frameon=False, fontsize=6)
    ax_m.set_title("(a) mass", fontsize=9)
    ax_l.set_title("(b) length", fontsize=9)
    return fig
