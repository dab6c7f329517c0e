"""The reproduce report page: index.html built from a run's folder, checked as text and in a
real (headless) Chromium: every image decodes, every video reads its metadata, no console
errors, a screenshot that is not blank."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
from html.parser import HTMLParser
from pathlib import Path

import imageio.v2 as imageio
import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from rodbreak.studies.reproduce import PAPER_VALUES, write_report
from rodbreak.output.report_page import PAGE_NAME, TABLE_ROWS, write_report_page

BROWSERS = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")
BROWSER_TIMEOUT_S = 120


def browser() -> str | None:
    """The first Chromium-like browser on PATH, or None."""
    return next((path for path in map(shutil.which, BROWSERS) if path), None)


def tiny_figure(path: Path, colour: str) -> None:
    """A small PNG (or PDF by suffix) figure."""
    fig = Figure(figsize=(2.0, 1.5), dpi=60)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    ax.plot([0, 1, 2], [0, 2, 1], color=colour)
    fig.savefig(path)


def tiny_movie(stem: Path) -> None:
    """stem.mp4 (H.264, as rodbreak.output.movie writes it) and stem.gif of a few coloured frames."""
    frames = [np.full((48, 64, 3), (40 * k, 200 - 30 * k, 90), np.uint8) for k in range(6)]
    with imageio.get_writer(stem.with_suffix(".mp4"), format="FFMPEG", mode="I", fps=5, codec="libx264",
                            pixelformat="yuv420p", macro_block_size=1, ffmpeg_log_level="error") as writer:
        for frame in frames:
            writer.append_data(frame)
    with imageio.get_writer(stem.with_suffix(".gif"), format="GIF", mode="I", duration=200, loop=0) as writer:
        for frame in frames:
            writer.append_data(frame)


def fake_reproduce(folder: Path) -> dict:
    """A small folder laid out as reproduce writes it: summaries, figures, a movie, tables and
    report.json (written by write_report, so with the real comparisons)."""
    phase, cascades, quench = folder / "phase_diagram", folder / "cascades", folder / "quench"
    for sub in (phase / "sweep", cascades, quench):
        sub.mkdir(parents=True)
    tiny_figure(phase / "phase_diagram.png", "tab:blue")
    tiny_figure(phase / "phase_diagram.pdf", "tab:blue")
    tiny_figure(cascades / "cascade_0deg_snapshots.png", "tab:red")
    tiny_movie(cascades / "cascade_0deg")
    (phase / "phase_diagram_bins.csv").write_text(
        "twist_lo_rad,kappa_lo_1/m,mean_fragments\n0.0,5.0,3.5\n1.5,5.0,<b>2</b>\n")
    rows = "\n".join(f"{k},{0.1 * k:.3f},ok" for k in range(TABLE_ROWS + 5))
    (phase / "sweep" / "results.csv").write_text(f"point,twist_rad,status\n{rows}\n")
    (quench / "quench_by_speed.csv").write_text("speed_m_s,mean_fragments\n0.001,2.5\n0.01,3.0\n")
    phase_summary = {"fracture_model": "dynamic", "material": "spaghetti", "C": 1.354, "C_stderr": 0.004,
                     "binary_onset_twist_deg": 243.5, "table": str(phase / "sweep" / "results.csv"),
                     "files": [str(phase / n) for n in ("phase_diagram.png", "phase_diagram.pdf",
                                                        "phase_diagram_bins.csv", "summary.json")]}
    (phase / "summary.json").write_text(json.dumps(
        {**phase_summary, "table": "sweep/results.csv",
         "files": ["phase_diagram.png", "phase_diagram.pdf", "phase_diagram_bins.csv", "summary.json"]}))
    quench_summary = {"fracture_model": "dynamic", "length_exponent": -0.25, "length_exponent_stderr": 0.001,
                      "number_exponent": 0.21, "number_exponent_stderr": float("nan"),
                      "slowest_speed_m_s": 1e-3, "mean_fragments_at_slowest": 2.5,
                      "files": [str(quench / "quench_by_speed.csv")]}
    cascade = {"twist_deg": 0.0, "n_fragments": 4, "fragment_lengths_m": [0.08, 0.04, 0.04, 0.08],
               "events": [{"time_s": 0.0}, {"time_s": 1.8e-4}], "paper_model": {"n_fragments": 4, "C": 1.49},
               "files": [str(cascades / n) for n in ("cascade_0deg_snapshots.png", "cascade_0deg.mp4",
                                                     "cascade_0deg.gif")]}
    report = {"mode": "quick", "phase_diagram": phase_summary, "cascades": [cascade], "quench": quench_summary,
              "paper_model": {"phase_diagram": {**phase_summary, "fracture_model": "paper", "C": 1.53, "files": []},
                              "quench": {**quench_summary, "fracture_model": "paper", "files": []}}}
    write_report(folder, report)
    return json.loads((folder / "report.json").read_text())


class Page(HTMLParser):
    """The tags of a page that load or link something, and its table cells."""

    def __init__(self) -> None:
        super().__init__()
        self.tags: list[tuple[str, dict]] = []

    def handle_starttag(self, tag, attrs) -> None:
        self.tags.append((tag, dict(attrs)))

    def attr(self, tag: str, name: str) -> list[str]:
        """The values of an attribute on every tag of a name."""
        return [a[name] for t, a in self.tags if t == tag and name in a]


def parse(path: Path) -> Page:
    """A parsed page."""
    page = Page()
    page.feed(path.read_text(encoding="utf-8"))
    return page


@pytest.fixture
def run_folder(tmp_path) -> Path:
    folder = tmp_path / "rodbreak-paper"
    fake_reproduce(folder)
    return folder


def test_page_shows_every_figure_movie_table_and_comparison(run_folder):
    path = write_report_page(run_folder)
    assert path == run_folder / PAGE_NAME
    text = path.read_text(encoding="utf-8")
    page = parse(path)
    assert sorted(page.attr("img", "src")) == ["cascades/cascade_0deg.gif", "cascades/cascade_0deg_snapshots.png",
                                               "phase_diagram/phase_diagram.png"]
    assert page.attr("video", "src") == ["cascades/cascade_0deg.mp4"]
    assert page.attr("video", "data-fallback") == ["cascades/cascade_0deg.gif"]
    assert "phase_diagram/phase_diagram.pdf" in page.attr("a", "href")
    report = json.loads((run_folder / "report.json").read_text())
    assert len(report["comparisons"]) == 2 * len(PAPER_VALUES)
    assert text.count("<tr><td class=\"text\">") == len(report["comparisons"])
    assert "1.354 ± 0.004" in text and report["rodbreak_version"] in text and report["created"] in text
    assert "first 20 of 25 rows" in text and "mean_fragments" in text
    assert "&lt;b&gt;2&lt;/b&gt;" in text and "<b>2</b>" not in text  # table text escaped
    assert "Cascade at 0 deg" in text and "Paper model" in text


def test_page_is_self_contained_with_relative_links_and_rebuilds(run_folder):
    first = write_report_page(run_folder).read_text(encoding="utf-8")
    page = parse(run_folder / PAGE_NAME)
    links = page.attr("img", "src") + page.attr("video", "src") + page.attr("a", "href")
    assert links and not page.attr("link", "href") and not page.attr("script", "src")
    for link in links:
        assert "://" not in link and not link.startswith("/"), link
        if not link.startswith("#"):
            assert (run_folder / link).is_file(), link
    assert not re.search(r"url\(|@import|https?:", first.split("<body>")[0])
    assert write_report_page(run_folder).read_text(encoding="utf-8") == first
    assert not list(run_folder.glob(".*partial*"))


def test_report_files_gain_the_page_where_listed(run_folder):
    report = json.loads((run_folder / "report.json").read_text())
    (run_folder / "report.json").write_text(json.dumps({**report, "files": ["report.json"]}))
    write_report_page(run_folder)
    write_report_page(run_folder)
    assert json.loads((run_folder / "report.json").read_text())["files"] == ["report.json", PAGE_NAME]


def test_page_without_report_uses_the_summaries(run_folder):
    (run_folder / "report.json").unlink()
    page = parse(write_report_page(run_folder))
    assert page.attr("img", "src") == ["phase_diagram/phase_diagram.png"]


def load_in_browser(page: Path, out: Path) -> tuple[str, list[str], Path]:
    """Load a page in headless Chromium: (DOM after its scripts ran, console lines, screenshot)."""
    exe = browser()
    if exe is None:
        pytest.skip("no Chromium-like browser on PATH (chromium, chromium-browser, google-chrome): "
                    "apt-get install chromium")
    screenshot = out / "screenshot.png"
    command = [exe, "--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
               "--no-first-run", "--no-default-browser-check", "--disable-extensions", "--mute-audio",
               f"--user-data-dir={out / 'profile'}", "--enable-logging=stderr", "--v=0",
               "--hide-scrollbars", "--force-device-scale-factor=1", "--window-size=1280,2000",
               "--virtual-time-budget=10000", f"--screenshot={screenshot}", "--dump-dom", page.as_uri()]
    try:
        run = subprocess.run(command, capture_output=True, text=True, timeout=BROWSER_TIMEOUT_S)
    except subprocess.TimeoutExpired:
        pytest.fail(f"{exe} did not finish within {BROWSER_TIMEOUT_S} s")
    assert run.returncode == 0 and "<html" in run.stdout, run.stderr[-3000:]
    console = [line for line in run.stderr.splitlines() if "CONSOLE" in line or "Uncaught" in line]
    return run.stdout, console, screenshot


def media_check(dom: str) -> dict[str, str]:
    """The attributes the page's script wrote on #media-check."""
    tag = re.search(r'<p id="media-check"([^>]*)>', dom)
    assert tag, "no #media-check in the page"
    return dict(re.findall(r'([\w-]+)="([^"]*)"', tag.group(1)))


def test_page_loads_in_chromium_without_errors(run_folder, tmp_path):
    page = write_report_page(run_folder)
    dom, console, screenshot = load_in_browser(page, tmp_path)
    check = media_check(dom)
    assert check["data-status"] == "ok", check
    assert (check["data-images"], check["data-videos"]) == ("2", "1"), check
    assert "of 2 images and 1 of 1 videos load" in dom
    assert console == []
    image = imread_png(screenshot)
    assert image.shape[0] >= 500 and image.shape[1] >= 500
    grey = image[..., :3].mean(axis=-1)
    assert grey.std() > 0.05 and (grey < 0.5).mean() > 0.002  # text and figures, not a blank page


@pytest.mark.slow  # a second browser run (2 s); the page and its check load in the default set
def test_browser_check_reports_broken_media(run_folder, tmp_path):
    (run_folder / "phase_diagram" / "phase_diagram.png").write_bytes(b"not a png")
    (run_folder / "cascades" / "cascade_0deg.mp4").write_bytes(b"not a movie")
    page = write_report_page(run_folder)
    dom, console, _ = load_in_browser(page, tmp_path)
    check = media_check(dom)
    assert check["data-status"] == "failed"
    assert check["data-bad-images"] == "phase_diagram/phase_diagram.png"
    assert check["data-bad-videos"] == "cascades/cascade_0deg.mp4"
    assert "<video" not in dom and 'src="cascades/cascade_0deg.gif"' in dom  # the GIF stands in
    assert console == []


def imread_png(path: Path) -> np.ndarray:
    """A PNG as floats in [0, 1] (matplotlib)."""
    from matplotlib.image import imread

    assert path.is_file() and path.stat().st_size > 0, f"no screenshot at {path}"
    return imread(path)
