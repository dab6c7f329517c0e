"""The reproduce report as one static page: index.html beside report.json.

The page is built only from what the folder holds (report.json, the experiments' summary.json
files and the files they list), so it can be rebuilt at any time: write_report_page(folder).
It needs no network and no external CSS or JavaScript; every link is relative, so a moved or
copied folder still shows. Each experiment gets a section with its numbers, its figures (PNG,
the PDF linked beside), its movies (MP4 in an HTML5 video, the GIF as fallback) and the first
rows of its tables (CSV); the paper-versus-measured comparisons of report.json come first.

A small inline script checks, once the page has loaded, that every image decoded and every
video read its metadata; it swaps a video that cannot play for its GIF and writes the verdict
into the page's footer (#media-check, attributes data-status, data-images, data-videos, ...).
"""

from __future__ import annotations

import html
import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

from .io import atomic_write, dump_json

PAGE_NAME = "index.html"
REPORT_NAME = "report.json"
SUMMARY_NAME = "summary.json"

FIGURE_SUFFIXES = (".png",)
MOVIE_SUFFIXES = (".mp4", ".gif")
TABLE_SUFFIXES = (".csv",)

#: most rows of a table shown on the page (the CSV linked beside holds them all)
TABLE_ROWS = 20

#: longest list of numbers shown in a section's numbers table
MAX_LIST = 12

#: longest text of a table cell shown (longer text is cut, with an ellipsis)
MAX_CELL = 40

#: section titles of report.json's keys (the paper's figure numbers)
TITLES = {"phase_diagram": "Phase diagram (paper Fig. 1e)",
          "critical_ellipse": "Critical stress ellipse (paper Fig. 1f)",
          "cascades": "Cascade (paper Figs. 1b,d and 3a,b)",
          "quench": "Quench scaling (paper Fig. 2d,e)",
          "paper_model": "Paper model (instantaneous fracture, 50 elements)"}

STYLE = """
body { font-family: system-ui, sans-serif; margin: 1.5em auto; max-width: 1200px; padding: 0 1em;
       color: #1b1b1b; background: #fff; line-height: 1.4; }
h1 { font-size: 1.6em; margin-bottom: 0.2em; }
h2 { border-bottom: 1px solid #ccc; padding-bottom: 0.2em; margin-top: 2em; }
.meta, .note, footer { color: #555; font-size: 0.9em; }
nav ul { columns: 2; padding-left: 1.2em; }
table { border-collapse: collapse; font-size: 0.85em; margin: 0.5em 0; }
th, td { border: 1px solid #ddd; padding: 0.2em 0.5em; text-align: right; vertical-align: top; }
th { background: #f2f2f2; }
.table td, .table th { white-space: nowrap; }
td.text, th.text { text-align: left; }
.scroll { overflow-x: auto; max-width: 100%; }
.media { display: flex; flex-wrap: wrap; gap: 1em; align-items: flex-start; }
figure { margin: 0; max-width: 100%; }
figure img, figure video { max-width: 100%; height: auto; border: 1px solid #eee; }
figure.figure img { max-height: 720px; }
figcaption { font-size: 0.85em; color: #444; }
.missing { color: #a00; }
"""

SCRIPT = """
(function () {
  "use strict";
  function settle(video) {
    return new Promise(function (resolve) {
      if (video.readyState >= 1) { resolve(true); return; }
      if (video.error) { resolve(false); return; }
      video.addEventListener("loadedmetadata", function () { resolve(true); }, {once: true});
      video.addEventListener("error", function () { resolve(false); }, {once: true});
      window.setTimeout(function () { resolve(video.readyState >= 1); }, 8000);
    });
  }
  function fallBack(video) {
    var gif = video.getAttribute("data-fallback");
    if (!gif) { return; }
    var img = document.createElement("img");
    img.src = gif;
    img.alt = video.getAttribute("aria-label") || "";
    video.replaceWith(img);
  }
  window.addEventListener("load", function () {
    var check = document.getElementById("media-check");
    var images = Array.prototype.slice.call(document.images).filter(function (img) {
      return !img.closest("video");
    });
    var badImages = images.filter(function (img) { return !(img.complete && img.naturalWidth > 0); });
    var videos = Array.prototype.slice.call(document.querySelectorAll("video"));
    Promise.all(videos.map(settle)).then(function (states) {
      var badVideos = videos.filter(function (video, i) { return !states[i]; });
      check.setAttribute("data-images", String(images.length));
      check.setAttribute("data-bad-images", badImages.map(function (img) {
        return img.getAttribute("src"); }).join(" "));
      check.setAttribute("data-videos", String(videos.length));
      check.setAttribute("data-bad-videos", badVideos.map(function (video) {
        return video.getAttribute("src"); }).join(" "));
      check.setAttribute("data-status", badImages.length || badVideos.length ? "failed" : "ok");
      check.textContent = "Media check: " + (images.length - badImages.length) + " of " +
        images.length + " images and " + (videos.length - badVideos.length) + " of " +
        videos.length + " videos load in this browser" +
        (badVideos.length ? " (the GIF is shown for a video that cannot play)." : ".");
      badVideos.forEach(fallBack);
    });
  });
})();
"""


@dataclass
class Section:
    """One experiment on the page: its title, anchor, numbers and files (relative to the folder)."""

    title: str
    anchor: str
    values: dict = field(default_factory=dict)
    files: list[str] = field(default_factory=list)


def _read_json(path: Path) -> dict | None:
    """A JSON object from path, or None where the file is missing or not a JSON object."""
    try:
        value = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return value if isinstance(value, dict) else None


def _posix_relative(path: str, base: Path, root: Path) -> str:
    """A path written relative to base, as a POSIX path relative to root."""
    return Path(os.path.relpath((base / path).resolve(), root.resolve())).as_posix()


def _node_files(node: dict, base: Path, root: Path) -> list[str]:
    """The files (and table) a summary lists, relative to root, each once, in order."""
    listed = node.get("files") or []
    listed = [listed] if isinstance(listed, str) else list(listed)
    if isinstance(node.get("table"), str):
        listed.append(node["table"])
    out: list[str] = []
    for item in listed:
        if isinstance(item, str) and item:
            rel = _posix_relative(item, base, root)
            if rel not in out:
                out.append(rel)
    return out


def _title(keys: tuple, node: dict) -> str:
    """A section title from its keys in report.json (e.g. ('paper_model', 'quench'))."""
    words = []
    for key in keys:
        if isinstance(key, int):
            continue
        if key == "cascades" and isinstance(node.get("twist_deg"), (int, float)):
            words.append(f"Cascade at {node['twist_deg']:g} deg (paper Figs. 1b,d and 3a,b)")
        else:
            words.append(TITLES.get(key, str(key).replace("_", " ").capitalize()))
    if keys and isinstance(keys[-1], int) and not (keys[0] == "cascades" and "twist_deg" in node):
        words.append(str(keys[-1] + 1))
    return ": ".join(words) or "Results"


def _report_nodes(value, keys: tuple = ()):
    """(keys, summary) of every summary in report.json: a dict that lists files or a table."""
    if isinstance(value, dict):
        if "files" in value or "table" in value:
            yield keys, value
            return
        for key, item in value.items():
            if key != "comparisons":
                yield from _report_nodes(item, (*keys, key))
    elif isinstance(value, list):
        for index, item in enumerate(value):
            yield from _report_nodes(item, (*keys, index))


def _anchor(text: str, taken: set) -> str:
    """A unique id for a section from its title."""
    base = "".join(c if c.isalnum() else "-" for c in text.lower()).strip("-") or "section"
    base = "-".join(part for part in base.split("-") if part)
    anchor, n = base, 2
    while anchor in taken:
        anchor, n = f"{base}-{n}", n + 1
    taken.add(anchor)
    return anchor


def _scan(root: Path) -> list[str]:
    """Figures, movies and tables in root (not in hidden folders), relative to root."""
    suffixes = FIGURE_SUFFIXES + MOVIE_SUFFIXES + TABLE_SUFFIXES
    found = [p for p in sorted(root.rglob("*")) if p.is_file() and p.suffix.lower() in suffixes
             and not any(part.startswith(".") for part in p.relative_to(root).parts)]
    return [p.relative_to(root).as_posix() for p in found]


def report_sections(folder) -> list[Section]:
    """The sections of the page: the summaries report.json holds, then those of summary.json files
    it does not cover; without either, one section of the figures, movies and tables found."""
    root = Path(folder)
    taken: set = set()
    sections: list[Section] = []
    report = _read_json(root / REPORT_NAME) or {}
    for keys, node in _report_nodes(report):
        title = _title(keys, node)
        sections.append(Section(title, _anchor(title, taken), node, _node_files(node, root, root)))
    covered = {f for s in sections for f in s.files}
    for path in sorted(root.rglob(SUMMARY_NAME)):
        rel = path.relative_to(root)
        if rel.as_posix() in covered or any(part.startswith(".") for part in rel.parts):
            continue
        node = _read_json(path)
        if node is None:
            continue
        files = _node_files(node, path.parent, root)
        if rel.as_posix() not in files:
            files.append(rel.as_posix())
        title = " / ".join(rel.parent.parts) or "Summary"
        sections.append(Section(title, _anchor(title, taken), node, files))
    if not sections:
        files = _scan(root)
        if files:
            sections.append(Section("Files", _anchor("files", taken), {}, files))
    return sections


def _number(value) -> str:
    """A value as short text: floats to 4 significant digits, None (JSON null) as a dash."""
    if value is None:
        return "–"
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, float):
        return "nan" if not math.isfinite(value) else f"{value:.4g}"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_number(v) for v in value) + "]"
    return str(value)


def _shown(value) -> bool:
    """Whether a summary value goes into the numbers table: a scalar or a short list of scalars."""
    if value is None or isinstance(value, (bool, int, float, str)):
        return True
    return (isinstance(value, list) and len(value) <= MAX_LIST
            and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value))


def section_values(node: dict) -> dict[str, str]:
    """The numbers of a summary as text, nested summaries one level deep (key.subkey); lists of
    records (crack events) as their count."""
    out: dict[str, str] = {}
    for key, value in node.items():
        if key in ("files", "table"):
            continue
        if isinstance(value, dict):
            for sub, item in value.items():
                if _shown(item):
                    out[f"{key}.{sub}"] = _number(item)
        elif isinstance(value, list) and value and all(isinstance(v, dict) for v in value):
            out[f"{key} (count)"] = str(len(value))
        elif _shown(value):
            out[key] = _number(value)
    return out


def _e(text) -> str:
    """Text escaped for HTML (quotes too, for attributes)."""
    return html.escape(str(text), quote=True)


def _link(rel: str, label: str | None = None) -> str:
    """A relative link to a file of the folder."""
    return f'<a href="{_e(rel)}">{_e(label or Path(rel).name)}</a>'


def _values_html(values: dict[str, str]) -> str:
    """A two-column table of a section's numbers."""
    if not values:
        return ""
    rows = "".join(f'<tr><th class="text">{_e(k)}</th><td>{_e(v)}</td></tr>' for k, v in values.items())
    return f'<div class="scroll"><table class="values">{rows}</table></div>'


def _figure_html(rel: str, files: list[str]) -> str:
    """A PNG figure linking to itself, with its PDF (same stem) beside where listed."""
    pdf = rel[: -len(Path(rel).suffix)] + ".pdf"
    extra = f" · {_link(pdf, 'PDF')}" if pdf in files else ""
    return (f'<figure class="figure"><a href="{_e(rel)}"><img src="{_e(rel)}" alt="{_e(Path(rel).stem)}">'
            f"</a><figcaption>{_e(Path(rel).name)}{extra}</figcaption></figure>")


def _movie_html(mp4: str | None, gif: str | None) -> str:
    """A movie: the MP4 in an HTML5 video with the GIF as fallback, or the GIF alone."""
    name = Path(mp4 or gif).stem
    links = " · ".join(_link(p, Path(p).suffix[1:].upper()) for p in (mp4, gif) if p)
    if mp4 is None:
        body = f'<img src="{_e(gif)}" alt="{_e(name)}">'
    else:
        fallback = f'<img src="{_e(gif)}" alt="{_e(name)}">' if gif else _link(mp4)
        data = f' data-fallback="{_e(gif)}"' if gif else ""
        body = (f'<video controls preload="metadata" src="{_e(mp4)}" aria-label="{_e(name)}"{data}>'
                f"{fallback}</video>")
    return f'<figure class="movie">{body}<figcaption>{_e(name)} · {links}</figcaption></figure>'


def _cut(value):
    """A table cell's text cut to MAX_CELL characters (an ellipsis marks the cut); other values as they are."""
    if isinstance(value, str) and len(value) > MAX_CELL:
        return value[: MAX_CELL - 1] + "…"
    return value


def table_html(path: Path, rel: str, rows: int = TABLE_ROWS) -> str:
    """The first rows of a CSV as an HTML table (pandas, text escaped) with its size and a link."""
    try:
        frame = pd.read_csv(path)
    except (OSError, ValueError, pd.errors.ParserError) as error:
        return f'<p class="missing">{_e(rel)} could not be read: {_e(error)}</p>'
    frame = frame.rename(columns=lambda c: "" if str(c).startswith("Unnamed: ") else c)
    shown = (f"first {rows} of {len(frame)} rows" if len(frame) > rows else f"{len(frame)} rows")
    head = frame.head(rows).copy()
    for column in head.columns:
        if not pd.api.types.is_numeric_dtype(head[column]):
            head[column] = head[column].map(_cut)
    body = head.to_html(index=False, border=0, escape=True, na_rep="",
                                    float_format=lambda v: f"{v:.6g}")
    return (f'<div class="table"><p class="note">{_link(rel, rel)}: {shown}, {frame.shape[1]} columns</p>'
            f'<div class="scroll">{body}</div></div>')


def section_html(section: Section, root: Path) -> str:
    """One section: heading, numbers, figures, movies, tables, other files, missing files."""
    present = [f for f in section.files if (root / f).is_file()]
    missing = [f for f in section.files if f not in present]
    suffix = {f: Path(f).suffix.lower() for f in present}
    figures = [_figure_html(f, present) for f in present if suffix[f] in FIGURE_SUFFIXES]
    stems: dict[str, dict[str, str]] = {}
    for f in present:
        if suffix[f] in MOVIE_SUFFIXES:
            stems.setdefault(f[: -len(suffix[f])], {})[suffix[f]] = f
    movies = [_movie_html(m.get(".mp4"), m.get(".gif")) for m in stems.values()]
    tables = [table_html(root / f, f) for f in present if suffix[f] in TABLE_SUFFIXES]
    shown = {f for f in present if suffix[f] in FIGURE_SUFFIXES + MOVIE_SUFFIXES + TABLE_SUFFIXES}
    shown |= {f[: -len(suffix[f])] + ".pdf" for f in present if suffix[f] in FIGURE_SUFFIXES}
    others = [f for f in present if f not in shown]
    parts = [f'<section id="{_e(section.anchor)}"><h2>{_e(section.title)}</h2>',
             _values_html(section_values(section.values))]
    if figures:
        parts.append(f'<div class="media">{"".join(figures)}</div>')
    if movies:
        parts.append(f'<div class="media">{"".join(movies)}</div>')
    parts += tables
    if others:
        parts.append('<p class="note">Other files: ' + ", ".join(_link(f, f) for f in others) + "</p>")
    if missing:
        parts.append('<p class="missing">Listed but not found: ' + ", ".join(_e(f) for f in missing) + "</p>")
    parts.append("</section>")
    return "\n".join(p for p in parts if p)


def comparisons_html(comparisons: list) -> str:
    """report.json's comparisons as a table: quantity, model, measured (± stderr), paper, note."""
    rows = []
    for c in comparisons:
        if not isinstance(c, dict):
            continue
        measured = _number(c.get("measured"))
        if isinstance(c.get("measured_stderr"), (int, float)):
            measured += f" ± {_number(float(c['measured_stderr']))}"
        rows.append(f'<tr><td class="text">{_e(c.get("quantity", ""))}</td>'
                    f'<td class="text">{_e(c.get("model", ""))}</td><td>{_e(measured)}</td>'
                    f'<td>{_e(_number(c.get("paper")))}</td><td class="text">{_e(c.get("note", ""))}</td></tr>')
    if not rows:
        return ""
    head = ('<tr><th class="text">quantity</th><th class="text">model</th><th>measured</th>'
            '<th>paper</th><th class="text">note</th></tr>')
    return ('<section id="comparisons"><h2>Measured and the paper</h2><div class="scroll">'
            f'<table class="comparisons">{head}{"".join(rows)}</table></div></section>')


def page_html(folder) -> str:
    """The whole page of a reproduce folder as text (self-contained: inline style and script)."""
    root = Path(folder)
    report = _read_json(root / REPORT_NAME) or {}
    sections = report_sections(root)
    comparisons = comparisons_html(report.get("comparisons") or [])
    meta = [f"rodbreak {_e(report.get('rodbreak_version', 'version unknown'))}"]
    if report.get("created"):
        meta.append(f"created {_e(report['created'])}")
    if report.get("mode"):
        meta.append(f"{_e(report['mode'])} set")
    toc = ([('comparisons', 'Measured and the paper')] if comparisons else []) + \
        [(s.anchor, s.title) for s in sections]
    nav = "".join(f'<li><a href="#{_e(a)}">{_e(t)}</a></li>' for a, t in toc)
    report_link = f" · {_link(REPORT_NAME)}" if (root / REPORT_NAME).is_file() else ""
    body = "\n".join([comparisons, *(section_html(s, root) for s in sections)])
    return f"""<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>rodbreak: fracture cascades, the paper's figures</title>
<style>{STYLE}</style>
</head>
<body>
<header>
<h1>Controlling fracture cascades through twisting and quenching: the figures</h1>
<p class="meta">{" · ".join(meta)}{report_link}</p>
</header>
<nav><ul>{nav}</ul></nav>
<main>
{body}
</main>
<footer><p id="media-check" data-status="pending">Media check: pending (needs JavaScript).</p></footer>
<script>{SCRIPT}</script>
</body>
</html>
"""


def write_report_page(folder) -> Path:
    """Write folder/index.html (atomic) from what the folder holds; where report.json lists files
    at its top level, index.html is added to them. Returns the page's path."""
    root = Path(folder)
    page = root / PAGE_NAME
    with atomic_write(page, "w") as fh:
        fh.write(page_html(root))
    report = _read_json(root / REPORT_NAME)
    if report is not None and isinstance(report.get("files"), list) and PAGE_NAME not in report["files"]:
        dump_json({**report, "files": [*report["files"], PAGE_NAME]}, root / REPORT_NAME)
    return page
