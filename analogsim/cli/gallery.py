"""The gallery document: ``python -m analogsim.cli.gallery [DOCS]``.

Draws every demo's computer diagram and picture into ``DOCS/figures/``
(default: the checkout's ``docs/``) and writes ``DOCS/gallery.md`` around
them; replays ``DOCS/tutorial.md`` and keeps the pictures its commands draw.  The text of the document depends only on :data:`analogsim.demos.DEMOS`,
so a test can check that it is in step without drawing anything.
"""

from __future__ import annotations

import sys
from pathlib import Path

from ..demos import DEMOS, demo_board, draw_demo
from ..io.output import write_text

__all__ = ["gallery_markdown", "write_gallery", "FIGURES", "TUTORIAL_PICTURES"]

#: The folder of the pictures, beside the document.
FIGURES = "figures"

_INTRO = """\
# Gallery

Classic problems of the analog computer, each a board with its problem file in
`patchboards/`, and the report's own set-ups. For every demo, `analogsim demo NAME`
runs the board and checks it against the exact digital solution of its problem (it
exits 1 if the check fails); `analogsim demo NAME --plot DIR` also draws the board's
computer diagram and the picture the machine would have put on paper: a strip chart
from the recorder, or a sheet from the X-Y plotter. `analogsim demo list` lists them.

The diagrams are drawn from the boards by `analogsim draw` (amplifiers as triangles
with their input gains, integrators with the IC on top, pots as circles with their
settings, recorder pens hung from the nets they record; [computer diagrams](diagrams.md)
says how they are laid out). This page and its pictures are written by
`python -m analogsim.cli.gallery`; do not edit them by hand.

Every demo can also be turned by hand: `analogsim panel patchboards/BOARD` opens its
front panel, the pots as knobs over the oscilloscope in repetitive operation, with the
overload lamps ([the front panel](panel.md)); [the short course](notebooks/) works
through several of these boards in notebooks.
"""


def gallery_markdown() -> str:
    """The text of ``gallery.md``."""
    out = [_INTRO]
    out.append("| demo | board | what it shows |")
    out.append("| --- | --- | --- |")
    for d in DEMOS.values():
        out.append(f"| [`{d.name}`](#{d.name}) | `patchboards/{d.board}` | {d.description} |")
    for d in DEMOS.values():
        diagram, picture = d.files(Path(FIGURES))
        kind = "X-Y plotter" if d.picture == "xy" else "strip chart"
        out += [
            "",
            f"## {d.name}",
            "",
            f"{d.description}. {d.about}",
            "",
            "```sh",
            f"analogsim demo {d.name} --plot pictures",
            "```",
            "",
            f"![computer diagram of {d.name}]({diagram.as_posix()})",
            "",
            f"![{kind} of {d.name}]({picture.as_posix()})",
        ]
    return "\n".join(out) + "\n"


#: The tutorial's pictures: what its commands write -> where the tutorial shows them.
TUTORIAL_PICTURES = {"spring.png": "tutorial-spring.png", "spring.svg": "tutorial-spring-diagram.svg"}


def write_gallery(docs: Path) -> list[Path]:
    """Draw every demo into ``docs/figures`` and write ``docs/gallery.md``; replay
    ``docs/tutorial.md`` and keep its pictures there too.  The files written."""
    import shutil
    import tempfile

    from .tutorial import replay

    folder = docs / FIGURES
    written: list[Path] = []
    for d in DEMOS.values():
        written += draw_demo(d, demo_board(d.name), folder)
    page = docs / "gallery.md"
    write_text(page, gallery_markdown())
    written.append(page)
    tutorial = docs / "tutorial.md"
    if tutorial.is_file():
        with tempfile.TemporaryDirectory() as work:
            replay(tutorial, Path(work))
            for made, shown in TUTORIAL_PICTURES.items():
                shutil.copyfile(Path(work) / made, folder / shown)
                written.append(folder / shown)
    return written


def main(argv: list[str] | None = None) -> int:
    from ..io.resources import repo_root

    args = sys.argv[1:] if argv is None else argv
    root = repo_root()
    docs = Path(args[0]) if args else (root / "docs" if root else Path("docs"))
    for path in write_gallery(docs):
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
