"""The body model's strength milestones in ``docs/reproduction.md`` ("Young bodies").

A property of the installed body model, not of the results: ``infantroll body
--validate``'s lift check (:mod:`infantroll.body.validate`) at each age of a study, next
to the ages at which MIMo v2 reports the same lifts. Stated in the reproduction document
because, with the best rho per model, it bears on why young bodies roll or not.
"""

from __future__ import annotations

from collections.abc import Sequence

from infantroll.report.document import Document, Heading, Paragraph


def lift_rows(ages: Sequence[float]) -> list[tuple[str, str, str, str, str]]:
    """Per age: finding, MIMo v2's ages, this body's lifts, the threshold, a verdict."""
    from infantroll.body.validate import LIFT_CLEARANCE_M, MIMO_V2_MILESTONES, lifts

    reference = ", ".join(f"{k} from about {v:g} mo"
                          for k, v in MIMO_V2_MILESTONES.items()) + " (MIMo v2)"
    rows = []
    for age in ages:
        clearance = lifts(float(age))
        parts, verdicts = [], []
        for name, expected in MIMO_V2_MILESTONES.items():
            done = clearance[name] >= LIFT_CLEARANCE_M
            parts.append(f"{name} {'yes' if done else 'no'} "
                         f"({1000 * clearance[name]:.0f} mm clearance)")
            if done != (age >= expected):
                verdicts.append(f"{name} {'earlier than' if done else 'missing unlike'} "
                                "MIMo v2")
        rows.append((f"strength milestones of the body model, {age:g} mo "
                     "(`body --validate` procedure)", reference, "; ".join(parts),
                     f"threshold {1000 * LIFT_CLEARANCE_M:.0f} mm",
                     ", ".join(verdicts) or "as MIMo v2"))
    return rows


def lift_section(doc: Document, ages: Sequence[float]) -> None:
    """Add the "Young bodies" section for a study's ``ages`` to ``doc``."""
    doc.add(Heading("Young bodies: what the body model can lift"),
            Paragraph("Computed from the installed body model when this document was "
                      "generated (versions.json names the versions the runs used); "
                      "together with the best rho per model above it bears on why "
                      "young bodies roll or not."))
    doc.table(("finding", "reference", "this body", "", "verdict"), lift_rows(ages))
