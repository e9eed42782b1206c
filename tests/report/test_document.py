from infantroll.report.document import Bullets, Document, Heading, Image, Paragraph


def test_markdown_and_html_render_the_same_blocks():
    doc = Document("T")
    doc.add(Heading("Section"), Paragraph("a < b"), Bullets(("x", "y")),
            Image("figures/f.png", "cap"))
    doc.table(("h1", "h2"), [(1, "a|b")])
    md, html = doc.markdown(), doc.html()
    assert md.startswith("# T\n") and "## Section" in md and "- x" in md
    assert "| 1 | a\\|b |" in md and "![cap](figures/f.png)" in md
    assert "<h2>Section</h2>" in html and "a &lt; b" in html and "<td>a|b</td>" in html
    assert '<img src="figures/f.png" alt="cap">' in html
