"""Sphinx extension: math rendered offline, at build time, by matplotlib's mathtext.

Sphinx's default math renderer, MathJax, loads its script from the network when a page is
viewed; ``sphinx.ext.imgmath`` needs LaTeX. This renderer (``html_math_renderer =
"mathtext"``) draws every ``$...$`` and ``$$...$$`` of the Markdown pages (myst's
``dollarmath``) as an SVG with matplotlib, which the docs already need, into
``_images/math/`` (one file per formula, named by its hash), so the site shows its formulas
with no network and no TeX installation. The formulas are written in the subset of TeX that
mathtext reads (no environments such as ``aligned``: one display per equation); GitHub renders
the same Markdown with its own MathJax.

A formula mathtext cannot read fails the build, naming the page and the formula.
"""

from __future__ import annotations

import hashlib
import html
import pathlib
import posixpath

from docutils import nodes
from sphinx.errors import ExtensionError

__all__ = ["render", "setup", "visit_displaymath", "visit_math"]

#: Font sizes [pt] of inline and displayed formulas (the theme's body text is about 16 px).
INLINE_PT, DISPLAY_PT = 13.0, 15.0
#: mathtext's font set: Computer Modern, as LaTeX prints formulas.
FONTSET = "cm"


def render(latex: str, folder: pathlib.Path, size: float) -> tuple[str, float]:
    """Draw ``$latex$`` as ``folder/<hash>.svg``; return (file name, depth [pt]).

    The depth is how far the formula reaches below its baseline, for aligning an inline
    formula with the text around it.
    """
    import matplotlib
    from matplotlib.figure import Figure
    from matplotlib.font_manager import FontProperties
    from matplotlib.mathtext import MathTextParser

    key = hashlib.sha256(f"{FONTSET}|{size}|{latex}".encode()).hexdigest()[:20]
    name = f"{key}.svg"
    folder.mkdir(parents=True, exist_ok=True)
    text = f"${latex}$"
    # as matplotlib.mathtext.math_to_image, with no date in the file (the same build, the
    # same bytes)
    with matplotlib.rc_context({"mathtext.fontset": FONTSET, "svg.fonttype": "path",
                                "svg.hashsalt": key, "svg.id": key}):
        prop = FontProperties(size=size)  # here: it takes the font set in force when made
        try:
            width, height, depth, *_ = MathTextParser("path").parse(text, dpi=72, prop=prop)
        except ValueError as exc:
            raise ExtensionError(f"mathtext cannot read the formula {latex!r}: "
                                 f"{' '.join(str(exc).split())}") from None
        fig = Figure(figsize=(width / 72, height / 72))
        fig.text(0, depth / height, text, fontproperties=prop)
        fig.savefig(folder / name, dpi=72, format="svg", metadata={"Date": None})
    return name, float(depth)


def _image(self, node, latex: str, size: float) -> str:
    folder = pathlib.Path(self.builder.outdir) / self.builder.imagedir / "math"
    try:
        name, depth = render(latex, folder, size)
    except ExtensionError as exc:
        raise ExtensionError(f"{self.builder.current_docname}: {exc}") from None
    src = posixpath.join(self.builder.imgpath, "math", name)
    alt = html.escape(latex, quote=True)
    return f'<img class="math" src="{src}" alt="{alt}" style="vertical-align: {-depth:.2f}pt"/>'


def visit_math(self, node) -> None:
    """An inline formula: an image on the text's baseline."""
    self.body.append(f'<span class="math">{_image(self, node, node.astext(), INLINE_PT)}</span>')
    raise nodes.SkipNode


def visit_displaymath(self, node) -> None:
    """A displayed formula: a centred image, with its number if it has one."""
    number = node.get("number")
    label = (f'<span class="eqno">({number})</span>' if number else "")
    self.body.append(f'<div class="math notranslate">{label}'
                     f'{_image(self, node, node.astext().strip(), DISPLAY_PT)}</div>')
    raise nodes.SkipNode


def setup(app):
    app.add_html_math_renderer("mathtext", (visit_math, None), (visit_displaymath, None))
    return {"parallel_read_safe": True, "parallel_write_safe": True}
