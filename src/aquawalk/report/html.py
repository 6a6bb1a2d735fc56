"""The HTML report page: a summary table, a table of contents, sections, provenance and files.

The page reads from top to bottom: the title, a summary table (the twin's numbers beside the
paper's, each row linking to its section), the table of contents, one section per part of the
work (text, the outcome in words, tables, figures with captions that say what is plotted and what
to look for, videos, links to the files), then the provenance (version, commit, date,
parameters, seed, wall time per stage) and the list of every file written.

Adding a section is one call, ``report.section(title)``, which returns a :class:`Section`
to fill::

    s = report.section("Boom against free mount", intro="Why the mount matters ...")
    s.outcome("On the free mount the robot tips over when ...")
    s.add_table("Outcomes", ["mount", "fell"], rows)
    s.figure(fig, "boom_vs_free", "CoM and CoP of both mounts.", look_for="where the CoP ...")
    s.link("boom_vs_free/summary.json", "the numbers of this section")

``figure`` takes a :class:`matplotlib.figure.Figure` (saved in the report's figure format) or
the path of a file already written. The page is self-contained HTML with relative links; it is
rewritten atomically by :meth:`Report.write`, so a report written after every stage always holds
what was finished.
"""

from __future__ import annotations

import dataclasses
import html
import os
import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..files import write_text_atomic

if TYPE_CHECKING:
    from matplotlib.figure import Figure

_CSS = """
*, *::before, *::after { box-sizing: border-box; }
body { font-family: system-ui, -apple-system, "Segoe UI", sans-serif; line-height: 1.5; color: #222;
       max-width: 1200px; margin: 0 auto; padding: 1em 1.5em 3em; }
h1 { border-bottom: 2px solid #2a6f97; font-size: 1.8em; }
h2 { color: #2a6f97; margin-top: 2.2em; border-bottom: 1px solid #dde; }
h2 a.anchor { color: #bbb; text-decoration: none; font-size: 0.8em; margin-left: 0.3em; }
p, li { max-width: 75ch; }
.table-wrap { max-width: 100%; overflow-x: auto; margin: 1em 0; }
table { border-collapse: collapse; font-size: 0.9em; }
caption { caption-side: top; text-align: left; font-weight: 600; padding: 0.3em 0; }
td, th { border: 1px solid #ccc; padding: 4px 6px; vertical-align: top; overflow-wrap: break-word; }
th { background: #eef4f8; text-align: left; }
td.num { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
figure { margin: 1.5em 0; }
img, video { display: block; max-width: 100%; height: auto; border: 1px solid #ddd; }
figcaption { color: #444; font-size: 0.95em; max-width: 90ch; margin-top: 0.4em; }
figcaption .look { display: block; margin-top: 0.2em; }
.outcome { background: #f3f8ec; border-left: 4px solid #5a9a2a; padding: 0.6em 1em; margin: 1em 0;
           max-width: 90ch; }
.outcome::before { content: "Outcome: "; font-weight: 600; }
nav.toc ol { columns: 2 22em; }
.note { color: #555; font-size: 0.95em; }
ul.files { columns: 2 26em; font-size: 0.95em; }
code { overflow-wrap: anywhere; }
td.verdict { font-weight: 600; white-space: nowrap; }
td.verdict-reproduced { color: #2d7a1f; }
td.verdict-differs { color: #b3401a; }
td.verdict-held-by-the-boom { color: #8a6d00; }
td.verdict-beyond-the-paper { color: #555; }
"""

FigureEntry = tuple[str, str] | tuple[str, str, str]


def slug(text: str) -> str:
    """An HTML id made of the words of ``text``."""
    s = re.sub(r"[^a-z0-9]+", "-", text.lower()).strip("-")
    return s or "section"


@dataclasses.dataclass
class Section:
    """One part of the report; fill it with :meth:`paragraph`, :meth:`outcome`, :meth:`add_table`,
    :meth:`figure`, :meth:`video` and :meth:`link` (the lists may also be appended to directly)."""

    title: str
    anchor: str = ""
    paragraphs: list[str] = dataclasses.field(default_factory=list)
    outcomes: list[str] = dataclasses.field(default_factory=list)
    tables: list[tuple[str, Sequence[str], Sequence[Sequence[Any]]]] = dataclasses.field(default_factory=list)
    #: (relative path, caption) or (relative path, caption, what to look for)
    figures: list[FigureEntry] = dataclasses.field(default_factory=list)
    videos: list[tuple[str, str]] = dataclasses.field(default_factory=list)
    links: list[tuple[str, str]] = dataclasses.field(default_factory=list)
    report: Report | None = dataclasses.field(default=None, repr=False, compare=False)

    def paragraph(self, text: str) -> None:
        self.paragraphs.append(text)

    def outcome(self, text: str) -> None:
        """What the experiment showed, in words (drawn as a box next to its tables and figures)."""
        self.outcomes.append(text)

    def add_table(self, caption: str, header: Sequence[str], rows: Sequence[Sequence[Any]]) -> None:
        self.tables.append((caption, list(header), [list(r) for r in rows]))

    def figure(self, fig: Figure | str | Path, name: str | Path, caption: str, look_for: str = "") -> str:
        """Add a figure: a matplotlib figure saved as ``name`` (relative to the report's folder, no
        suffix) in the report's format, or an existing file ``fig``; returns its relative path."""
        rep = self._report()
        if isinstance(fig, (str, Path)):
            rel = rep.rel(fig)
        else:
            rel = rep.save_figure(fig, name)
        self.figures.append((rel, caption, look_for) if look_for else (rel, caption))
        return rel

    def video(self, path: str | Path, caption: str) -> str:
        rel = self._report().rel(path)
        self.videos.append((rel, caption))
        return rel

    def link(self, path: str | Path, description: str) -> str:
        """Link a file written for this section (also listed under the report's files)."""
        rel = self._report().rel(path)
        self.links.append((rel, description))
        return rel

    def _report(self) -> Report:
        if self.report is None:
            raise RuntimeError("a Section made by Report.section() is needed to add files")
        return self.report


#: the verdicts of the summary's rows: the twin's number agrees with the paper's, differs from it,
#: the outcome is the boom's (the rig holds the pitch: balance is judged on the free mount), or the
#: paper has no number to compare with
VERDICTS: tuple[str, ...] = ("reproduced", "differs", "held by the boom", "beyond the paper")

#: the repository's docs folder (an installed copy without it links no docs: the text stays plain)
DOCS_DIR = Path(__file__).resolve().parents[3] / "docs"
#: a reference to a doc in a page's text: ``docs/physics.md``
_DOC_REF = re.compile(r"docs/([A-Za-z0-9_-]+\.md)")


def numeric_verdict(ours: float | None, paper: float, rel_tol: float, unit: str = "") -> tuple[str, str]:
    """``("reproduced", why)`` when ``ours`` lies within ``rel_tol`` (a fraction) of ``paper``, else
    ``("differs", why)``; ``why`` says by how much, with ``unit``."""
    u = f" {unit}" if unit else ""
    if ours is None or ours != ours:
        return "differs", "no value in this run"
    off = abs(ours - paper) / abs(paper)
    pct = f"{100 * off:.2g}" if off < 1.0 else f"{100 * off:.0f}"
    where = f"{format_value(float(ours))}{u} against {format_value(float(paper))}{u}, {pct} % off"
    if off <= rel_tol:
        return "reproduced", f"{where} (within {100 * rel_tol:g} %)"
    return "differs", f"{where} (more than {100 * rel_tol:g} %)"


@dataclasses.dataclass(frozen=True)
class SummaryRow:
    quantity: str
    ours: Any
    paper: Any
    unit: str
    note: str
    anchor: str
    #: one of :data:`VERDICTS` ("" for none)
    verdict: str = ""
    #: the doc that explains the verdict (``docs/physics.md``) and the title of its section
    doc: str = ""
    doc_section: str = ""


class Report:
    """Collects sections and writes ``index.html`` next to the files it links."""

    def __init__(
        self, out_dir: str | Path, title: str, *, figure_format: str = "png", intro: str = ""
    ) -> None:
        self.out_dir = Path(out_dir)
        self.title = title
        self.intro = intro
        self.figure_format = figure_format
        self.sections: list[Section] = []
        self.summary: list[SummaryRow] = []
        #: provenance facts shown at the end (name: value)
        self.provenance: dict[str, Any] = {}
        #: wall time of each stage, s
        self.stage_times: dict[str, float] = {}
        #: files written, listed at the end: (relative path, description)
        self.files: list[tuple[str, str]] = []

    def section(self, title: str, *, intro: str = "", anchor: str = "") -> Section:
        """A new section at the end of the page (``intro``: its first paragraph)."""
        taken = {s.anchor for s in self.sections}
        a = anchor or slug(title)
        base, k = a, 2
        while a in taken:
            a, k = f"{base}-{k}", k + 1
        s = Section(title, anchor=a, report=self)
        if intro:
            s.paragraph(intro)
        self.sections.append(s)
        return s

    def add_summary(
        self,
        quantity: str,
        ours: Any,
        paper: Any = None,
        unit: str = "",
        note: str = "",
        section: Section | None = None,
        *,
        verdict: str = "",
        doc: str = "",
        doc_section: str = "",
    ) -> None:
        """A row of the summary table at the top: the twin's value beside the paper's, the
        ``verdict`` (one of :data:`VERDICTS`), ``note`` its one-line why, and the section of a doc
        that explains it (``doc``: ``docs/NAME.md``, ``doc_section``: the title of its section)."""
        if verdict and verdict not in VERDICTS:
            raise ValueError(f"verdict {verdict!r}: must be one of {', '.join(VERDICTS)}")
        self.summary.append(
            SummaryRow(
                quantity,
                ours,
                paper,
                unit,
                note,
                section.anchor if section else "",
                verdict,
                doc,
                doc_section,
            )
        )

    def add_file(self, path: str | Path, description: str) -> str:
        rel = self.rel(path)
        if rel not in {f for f, _ in self.files}:
            self.files.append((rel, description))
        return rel

    def rel(self, path: str | Path) -> str:
        return Path(os.path.relpath(Path(path), self.out_dir)).as_posix()

    def save_figure(self, fig: Figure, name: str | Path) -> str:
        """Save ``fig`` as ``out_dir/name`` in the report's format; returns the path shown on the page.

        A PDF cannot be shown in a page: then a PNG is written beside it for the page and the PDF is
        listed among the files."""
        from ..figures import save_figure

        path = save_figure(fig, self.out_dir / name, self.figure_format)
        if self.figure_format == "pdf":
            self.add_file(path, "figure (PDF)")
            path = save_figure(fig, self.out_dir / name, "png")
        return self.rel(path)

    # ---- rendering -------------------------------------------------------------------------------

    def render(self) -> str:
        e = html.escape
        parts = [
            "<!doctype html>",
            "<html lang='en'><head><meta charset='utf-8'>",
            "<meta name='viewport' content='width=device-width, initial-scale=1'>",
            f"<title>{e(self.title)}</title><style>{_CSS}</style></head><body>",
            f"<h1>{e(self.title)}</h1>",
        ]
        if self.intro:
            parts.append(f"<p>{_text(self.intro)}</p>")
        if self.summary:
            parts.append("<h2 id='summary'>Summary: the twin beside the paper</h2>")
            parts.append(
                _table("", ["", "twin (this run)", "paper", "unit", "verdict", "why"], self._summary_rows())
            )
        parts.append("<nav class='toc'><h2 id='contents'>Contents</h2><ol>")
        entries = [(s.anchor, s.title) for s in self.sections] + [
            ("provenance", "Provenance"),
            ("files", "Files"),
        ]
        parts.extend(f"<li><a href='#{e(a)}'>{e(t)}</a></li>" for a, t in entries)
        parts.append("</ol></nav>")
        n_fig = 0
        for s in self.sections:
            parts.append(f"<section id='{e(s.anchor)}'>")
            parts.append(f"<h2>{e(s.title)}<a class='anchor' href='#{e(s.anchor)}'>#</a></h2>")
            parts.extend(f"<p>{_text(p)}</p>" for p in s.paragraphs)
            parts.extend(f"<div class='outcome'>{_text(o)}</div>" for o in s.outcomes)
            for caption, header, rows in s.tables:
                parts.append(_table(caption, header, rows))
            for entry in s.figures:
                n_fig += 1
                path, caption = entry[0], entry[1]
                look = entry[2] if len(entry) > 2 else ""
                look_html = ""
                if look:
                    look_html = f"<span class='look'><b>What to look for:</b> {_text(look)}</span>"
                parts.append(
                    f"<figure id='figure-{n_fig}'><a href='{e(path)}'>"
                    f"<img src='{e(path)}' alt='{e(caption)}'></a>"
                    f"<figcaption><b>Figure {n_fig}.</b> {_text(caption)}{look_html}</figcaption></figure>"
                )
            for path, caption in s.videos:
                parts.append(
                    f"<figure><video controls preload='metadata' src='{e(path)}'></video>"
                    f"<figcaption>{_text(caption)} (<a href='{e(path)}'>{e(path)}</a>)</figcaption></figure>"
                )
            if s.links:
                parts.append("<p class='note'>Files of this section:</p><ul>")
                parts.extend(f"<li><a href='{e(p)}'>{e(p)}</a>: {_text(d)}</li>" for p, d in s.links)
                parts.append("</ul>")
            parts.append("</section>")
        parts.append("<section id='provenance'><h2>Provenance</h2>")
        prov = [[k.replace("_", " "), _plain(v)] for k, v in self.provenance.items()]
        parts.append(_table("", ["", ""], prov))
        if self.stage_times:
            rows = [[k, v] for k, v in self.stage_times.items()]
            rows.append(["total", sum(self.stage_times.values())])
            parts.append(
                _table("Wall time per stage (s; on a shared machine)", ["stage", "wall time (s)"], rows)
            )
        parts.append("</section>")
        parts.append("<section id='files'><h2>Files</h2><ul class='files'>")
        files = list(self.files)
        seen = {f for f, _ in files}
        for s in self.sections:
            for entry in s.figures:
                if entry[0] not in seen:
                    files.append((entry[0], f"figure: {s.title}"))
                    seen.add(entry[0])
            for p, _ in s.videos:
                if p not in seen:
                    files.append((p, f"video: {s.title}"))
                    seen.add(p)
            for p, d in s.links:
                if p not in seen:
                    files.append((p, d))
                    seen.add(p)
        parts.extend(f"<li><a href='{e(p)}'>{e(p)}</a>: {_text(d)}</li>" for p, d in files)
        parts.append("</ul></section></body></html>")
        return "\n".join(parts)

    def _summary_rows(self) -> list[list[Any]]:
        rows: list[list[Any]] = []
        for r in self.summary:
            why: Any = r.note
            if r.doc:
                why = _Why(r.note, r.doc, r.doc_section)
            rows.append(
                [
                    _Link(r.quantity, r.anchor) if r.anchor else r.quantity,
                    r.ours,
                    r.paper,
                    r.unit,
                    _Verdict(r.verdict),
                    why,
                ]
            )
        return rows

    def write(self) -> Path:
        """Write ``index.html``, with a copy of every doc it refers to under ``docs/`` beside it
        (so that its links to them resolve from the report's folder)."""
        page = self.render()
        for name in sorted(set(_DOC_REF.findall(page))):
            src = DOCS_DIR / name
            if src.is_file():
                write_text_atomic(self.out_dir / "docs" / name, src.read_text(encoding="utf-8"))
        return write_text_atomic(self.out_dir / "index.html", page)


@dataclasses.dataclass(frozen=True)
class _Link:
    text: str
    anchor: str


@dataclasses.dataclass(frozen=True)
class _Verdict:
    word: str


@dataclasses.dataclass(frozen=True)
class _Why:
    text: str
    doc: str
    section: str


def _doc_link(match: re.Match[str]) -> str:
    name = match.group(1)
    if not (DOCS_DIR / name).is_file():
        return match.group(0)
    return f"<a href='docs/{name}'>docs/{name}</a>"


def _text(text: str) -> str:
    """``text`` escaped for HTML, each reference to a doc (``docs/NAME.md``) a link to its copy
    beside the page (written by :meth:`Report.write`)."""
    return _DOC_REF.sub(_doc_link, html.escape(text))


def _plain(v: Any) -> str:
    if v is None:
        return "—"
    if isinstance(v, Mapping):
        return ", ".join(f"{k} {_plain(x)}" for k, x in v.items())
    return str(v)


def _table(caption: str, header: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    e = html.escape
    parts = ["<div class='table-wrap'><table>"]
    if caption:
        parts.append(f"<caption>{e(caption)}</caption>")
    if any(str(h) for h in header):
        parts.append("<thead><tr>" + "".join(f"<th>{e(str(h))}</th>" for h in header) + "</tr></thead>")
    parts.append("<tbody>")
    parts.extend("<tr>" + "".join(_cell(v) for v in row) + "</tr>" for row in rows)
    parts.append("</tbody></table></div>")
    return "".join(parts)


def format_value(v: Any) -> str:
    """A number as a reader wants it: 3 significant digits, no ``53.99999999996485``, ``—`` for none."""
    if v is None:
        return "—"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        if v != v:  # NaN
            return "—"
        if v == 0.0:
            return "0"
        return f"{v:.3g}".replace("-", "−")
    if isinstance(v, int):
        return str(v).replace("-", "−")
    return str(v)


def _cell(v: Any) -> str:
    e = html.escape
    if isinstance(v, _Link):
        return f"<td><a href='#{e(v.anchor)}'>{e(v.text)}</a></td>"
    if isinstance(v, _Verdict):
        cls = slug(v.word) if v.word else "none"
        return f"<td class='verdict verdict-{cls}'>{e(v.word) or '—'}</td>"
    if isinstance(v, _Why):
        where = f"docs/{v.doc.removeprefix('docs/')}"
        label = e(where + (f", ‘{v.section}’" if v.section else ""))
        found = (DOCS_DIR / where.removeprefix("docs/")).is_file()
        link = f"<a href='{e(where)}'>{label}</a>" if found else label
        return f"<td>{_text(v.text)}{' (' if v.text else ''}{link}{')' if v.text else ''}</td>"
    if isinstance(v, str):
        return f"<td>{_text(v)}</td>"
    cls = " class='num'" if isinstance(v, (int, float)) and not isinstance(v, bool) else ""
    return f"<td{cls}>{e(format_value(v))}</td>"
