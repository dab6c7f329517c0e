"""Packaging, metadata and documentation: the docs site builds in strict mode, CITATION.cff and
the README name the same paper, the extras the README names exist and the test extra pulls in
what the suite needs, a plain import loads neither dask nor pyarrow, and a scheduler asked for
without dask.distributed is refused in one line that names the extra."""

from __future__ import annotations

import importlib.util
import json
import re
import subprocess
import sys
import types
from pathlib import Path

import pytest

import rodbreak
from rodbreak import cli
from rodbreak.output import io
from rodbreak.errors import ParameterError
from rodbreak.studies.sweep import cluster, grid_points, run_sweep

try:  # Python >= 3.11
    import tomllib
except ModuleNotFoundError:  # pragma: no cover
    import tomli as tomllib

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
EXTRAS = PYPROJECT["project"]["optional-dependencies"]
PAPER_DOI = "10.1073/pnas.1802831115"
#: a DOI as it appears in text or a URL (ends before a closing bracket, quote or space)
DOI_PATTERN = re.compile(r"\b10\.\d{4,9}/[^\s)\]\"'<>]+")
#: optional modules a plain install lacks
OPTIONAL_MODULES = ("dask", "distributed", "pyarrow")


def requirement_name(requirement: str) -> str:
    """The normalised project name of a requirement string ('dask[distributed]>=2023.10' -> 'dask')."""
    return re.split(r"[\s\[<>=!~;]", requirement.strip(), maxsplit=1)[0].lower().replace("_", "-")


def resolved_extra(name: str, seen: frozenset = frozenset()) -> set[str]:
    """Project names an extra installs, following self-references like 'rodbreak[a,b]'."""
    names = set()
    for requirement in EXTRAS[name]:
        project = requirement_name(requirement)
        if project == "rodbreak":
            inner = re.search(r"\[([^\]]*)\]", requirement).group(1)
            for extra in (e.strip() for e in inner.split(",")):
                assert extra in EXTRAS, f"{name} refers to an extra {extra!r} that does not exist"
                if extra not in seen:
                    names |= resolved_extra(extra, seen | {name})
        else:
            names.add(project)
    return names


# --- the documentation site --------------------------------------------------------------------

@pytest.mark.slow  # a full MkDocs build (4 s); the docs' coverage of commands, options and fields stays in the default set
def test_docs_build_in_strict_mode(tmp_path):
    if importlib.util.find_spec("mkdocs") is None or importlib.util.find_spec("mkdocstrings") is None:
        pytest.skip('mkdocs and mkdocstrings are not installed: pip install -e ".[docs]"')
    site = tmp_path / "site"
    proc = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "--config-file",
                           str(ROOT / "mkdocs.yml"), "--site-dir", str(site)],
                          cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr[-4000:]
    assert "WARNING" not in proc.stderr, proc.stderr[-4000:]
    for page in ("index", "physics", "fracture_model", "cli", "api", "formats", "cite"):
        path = site / ("index.html" if page == "index" else f"{page}/index.html")
        assert path.is_file(), f"{page} was not built"
    api = (site / "api" / "index.html").read_text(encoding="utf-8")
    for name in ("rodbreak.Material", "rodbreak.Rod", "rodbreak.simulate", "rodbreak.replay",
                 "rodbreak.predict", "rodbreak.run_cascade", "rodbreak.CascadeResult",
                 "rodbreak.FractureEvent", "rodbreak.studies.sweep.run_sweep",
                 "rodbreak.studies.calibrate.calibrate_material"):
        assert f'id="{name}"' in api, f"{name} is missing from the API page"


def test_built_site_is_ignored_by_git():
    assert "site/" in (ROOT / ".gitignore").read_text(encoding="utf-8").splitlines()


#: the commands whose options the shared section "The material and the cascade" of docs/cli.md documents
SHARED_OPTIONS_COMMANDS = ("run", "shape", "converge")


def cli_page_sections(text: str) -> dict[str, str]:
    """docs/cli.md split at its '## ' headings: heading -> the section's text."""
    return dict(re.findall(r"^## (.+?)\n(.*?)(?=^## |\Z)", text, flags=re.M | re.S))


def names_flag(text: str, flag: str) -> bool:
    """Whether text names a flag in backticks as a whole ('`--seed' does not name '--see')."""
    return re.search(r"`" + re.escape(flag) + r"(?![\w-])", text) is not None


def undocumented_parameters(text: str) -> list[str]:
    """Every option flag (and argument) of the CLI that docs/cli.md does not name where it should.

    The group's options anywhere on the page; a command's in its own section (run, shape and
    converge: or the shared section). Parameters are told apart by param_type_name, as typer
    builds its commands on its own copy of click, whose Option class is not click.Option."""
    import typer

    sections = cli_page_sections(text)
    group = typer.main.get_command(cli.app)
    missing = [f"rodbreak {flag}" for param in group.params if param.param_type_name == "option"
               for flag in param.opts + param.secondary_opts if flag != "--help" and not names_flag(text, flag)]
    for name, _ in cli.entry.COMMANDS:
        section = sections.get(f"`rodbreak {name}`")
        if section is None:
            missing.append(f"section rodbreak {name}")
            continue
        if name in SHARED_OPTIONS_COMMANDS:
            section += sections["The material and the cascade"]
        for param in group.commands[name].params:
            if param.param_type_name == "option":
                missing += [f"{name} {flag}" for flag in param.opts + param.secondary_opts
                            if flag != "--help" and not names_flag(section, flag)]
            elif param.param_type_name == "argument":
                shown = param.metavar or param.name.upper()         # as --help shows it, e.g. CONFIG
                if f"`{shown}`" not in section:
                    missing.append(f"{name} argument {shown}")
    return missing


def test_cli_page_documents_every_command_and_option():
    text = (ROOT / "docs" / "cli.md").read_text(encoding="utf-8")
    assert not undocumented_parameters(text), f"docs/cli.md lacks {undocumented_parameters(text)}"


def test_the_cli_page_check_sees_options_and_arguments():
    import typer

    text = (ROOT / "docs" / "cli.md").read_text(encoding="utf-8")
    group = typer.main.get_command(cli.app)
    options = {name: [p for p in group.commands[name].params if p.param_type_name == "option"]
               for name, _ in cli.entry.COMMANDS}
    assert all(options.values()), "a command without options: the check would see none"
    assert "--twist" in {flag for p in options["run"] for flag in p.opts}
    # each of these, taken out of the page, is reported (a run option, a flag pair's second
    # flag, an option named only in the shared section, a sweep's argument, a global option)
    for flag, report in (("--seed", "run --seed"), ("--no-movie", "run --no-movie"),
                         ("--twist-damping", "shape --twist-damping"), ("CONFIG", "sweep argument CONFIG"),
                         ("--quiet", "rodbreak --quiet")):
        cut = re.sub(r"`" + re.escape(flag) + r"(?![\w-])", "`", text)
        assert report in undocumented_parameters(cut), flag
    # a flag that only begins a longer one is not documentation of it
    assert not names_flag("`--seeds`", "--seed") and names_flag("`--seed N`", "--seed")


def test_formats_page_names_every_stored_field():
    text = (ROOT / "docs" / "formats.md").read_text(encoding="utf-8")
    fields = (list(io.HISTORY_UNITS) + list(io.STATIC_UNITS) + list(io.ROD_ARRAYS)
              + list(io.EVENT_DTYPE.names) + list(io.MATERIAL_UNITS) + list(io.RESERVED_ATTRS)
              + ["events", "material/", "settings/", "final/", "initial/", "columns", "units"])
    summary_keys = ["n_fragments", "fragment_lengths_m", "late_fractures", "cascade_window_s", "kappa_c_per_m",
                    "sigma_c_pa", "C_peak", "min_fragment_length_m", "end_distance_m", "twist_rad",
                    "shape_relaxation_m", *rodbreak.cascade.RESOLUTION_KEYS]
    undocumented = sorted({f for f in fields + summary_keys if f"`{f}`" not in text})
    assert not undocumented, f"docs/formats.md does not name {undocumented}"
    assert f"`{io.FORMAT}`" in text or f'"{io.FORMAT}"' in text


# --- citation metadata -------------------------------------------------------------------------

def citation() -> dict:
    yaml = pytest.importorskip("yaml", reason='PyYAML is not installed: pip install -e ".[test]"')
    return yaml.safe_load((ROOT / "CITATION.cff").read_text(encoding="utf-8"))


def cff_articles(cff: dict) -> list[dict]:
    """The works CITATION.cff cites: its preferred citation and its references."""
    return [cff[key] for key in ("preferred-citation",) if key in cff] + list(cff.get("references", []))


def test_citation_cff_describes_the_software_and_cites_the_readmes_paper():
    cff = citation()
    assert str(cff["cff-version"]) == "1.2.0"
    for key in ("message", "title", "authors"):                  # required by the CFF 1.2.0 schema
        assert cff.get(key), f"CITATION.cff lacks {key}"
    assert cff["type"] == "software"
    assert str(cff["version"]) == PYPROJECT["project"]["version"] == rodbreak.__version__
    assert cff["license"] == "MIT"
    readme_dois = set(DOI_PATTERN.findall(README))
    assert PAPER_DOI in readme_dois
    papers = [work for work in cff_articles(cff) if str(work.get("doi")) in readme_dois]
    assert papers, f"CITATION.cff cites none of the README's DOIs {sorted(readme_dois)}"
    paper = papers[0]
    assert paper["type"] == "article"
    assert "Controlling fracture cascades through twisting and quenching" in paper["title"]
    assert [a["family-names"] for a in paper["authors"]] == ["Heisser", "Patil", "Stoop", "Villermaux",
                                                             "Dunkel"]
    assert "Proceedings of the National Academy of Sciences" in paper["journal"]
    assert (int(paper["year"]), int(paper["volume"]), int(paper["issue"]),
            int(paper["start"]), int(paper["end"])) == (2018, 115, 35, 8665, 8670)


def test_readme_and_cite_page_give_the_full_reference():
    section = README.split("## How to cite", 1)
    assert len(section) == 2, "README has no 'How to cite' section"
    for text in (section[1], (ROOT / "docs" / "cite.md").read_text(encoding="utf-8")):
        flat = " ".join(re.sub(r"^\s*>\s?", "", text, flags=re.M).split())   # blockquotes as plain text
        for fragment in ("Controlling fracture cascades through twisting and quenching", "Villermaux",
                         "Proceedings of the National Academy of Sciences", "115", "(35)",
                         "8665", "8670", "2018", PAPER_DOI):
            assert fragment in flat, f"{fragment!r} missing"


def test_license_is_mit_with_the_copyright_line():
    text = (ROOT / "LICENSE").read_text(encoding="utf-8")
    assert text.startswith("MIT License")
    assert "Copyright (c) 2026 The rodbreak developers" in text
    assert "THE SOFTWARE IS PROVIDED \"AS IS\"" in text


def test_changelog_has_a_section_for_this_version():
    text = (ROOT / "CHANGELOG.md").read_text(encoding="utf-8")
    assert "Keep a Changelog" in text
    assert re.search(rf"^## \[{re.escape(rodbreak.__version__)}\] - \d{{4}}-\d{{2}}-\d{{2}}$", text, re.M)


# --- extras ----------------------------------------------------------------------------------

def test_every_extra_the_docs_name_exists():
    texts = [README, *(p.read_text(encoding="utf-8") for p in (ROOT / "docs").glob("*.md")),
             (ROOT / ".ci" / "run").read_text(encoding="utf-8")]
    named = {extra.strip() for text in texts
             for group in re.findall(r"(?:\.|rodbreak)\[([A-Za-z0-9_,\- ]+)\]", text)
             for extra in group.split(",")}
    assert {"test", "distributed", "parquet", "docs", "bench"} <= named
    assert not named - set(EXTRAS), f"extras named but not in pyproject: {sorted(named - set(EXTRAS))}"
    assert cluster.DISTRIBUTED_INSTALL == 'pip install "rodbreak[distributed]"'


def test_dask_and_pyarrow_are_extras_and_the_test_extra_installs_them():
    core = {requirement_name(r) for r in PYPROJECT["project"]["dependencies"]}
    assert not core & {"dask", "distributed", "pyarrow", "mkdocs"}, core
    assert "dask" in resolved_extra("distributed") and "pyarrow" in resolved_extra("parquet")
    assert {"mkdocs", "mkdocstrings", "mkdocstrings-python"} <= resolved_extra("docs")
    assert {"jupytext", "nbformat", "nbclient", "ipykernel"} <= resolved_extra("notebook")
    assert {"pytest", "hypothesis", "pyyaml", "dask", "pyarrow", "mkdocs", "mkdocstrings",
            "jupytext", "nbclient", "ipykernel", "vtk"} <= resolved_extra("test")
    distributed_requirement = EXTRAS["distributed"][0].replace(" ", "")
    assert distributed_requirement.startswith("dask[distributed]"), distributed_requirement


# --- a plain install: no dask, no pyarrow at import ----------------------------------------------

#: run in a fresh interpreter: hide the optional modules (as a plain install lacks them), import
#: rodbreak and its command line, and report who tried to import them
HIDDEN_IMPORT_PROBE = r"""
import builtins, json, sys
HIDDEN = %r
for name in HIDDEN:                    # None in sys.modules: import fails, importlib.util.find_spec gives None
    sys.modules[name] = None
attempts = []
original_import = builtins.__import__

def recording_import(name, globals=None, locals=None, fromlist=(), level=0):
    if level == 0 and name.split(".")[0] in HIDDEN:
        attempts.append([name, (globals or {}).get("__name__")])
    return original_import(name, globals, locals, fromlist, level)

builtins.__import__ = recording_import
import rodbreak, rodbreak.cli, rodbreak.studies.sweep, rodbreak.output.io
code = rodbreak.cli.main(["sweep", "--help"])
print(json.dumps({"attempts": attempts, "loaded": [m for m in HIDDEN if sys.modules.get(m) is not None],
                  "code": code}))
"""


def run_python(code: str) -> dict:
    proc = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr[-4000:]
    return json.loads(proc.stdout.strip().splitlines()[-1])


def test_rodbreak_imports_without_dask_or_pyarrow_and_never_asks_for_them():
    report = run_python(HIDDEN_IMPORT_PROBE % (OPTIONAL_MODULES,))
    assert report["code"] == 0 and report["loaded"] == []
    by_rodbreak = [attempt for attempt in report["attempts"] if (attempt[1] or "").startswith("rodbreak")]
    assert by_rodbreak == [], f"rodbreak imports optional modules at import time: {by_rodbreak}"


@pytest.mark.slow  # a second interpreter; the test above checks the imports in the default set
def test_importing_rodbreak_and_its_cli_loads_no_dask_distributed():
    # dask itself may be loaded by pint and pyarrow by pandas where they are installed (their own
    # optional imports); dask.distributed is loaded only by rodbreak's sweep code, and only on use
    code = ("import json, sys, rodbreak, rodbreak.cli, rodbreak.studies.sweep; "
            "print(json.dumps({'loaded': [m for m in ('distributed', 'dask.distributed') if m in sys.modules]}))")
    assert run_python(code)["loaded"] == []


# --- a scheduler without dask.distributed ---------------------------------------------------------

@pytest.fixture
def without_distributed(monkeypatch):
    """dask.distributed hidden from imports, as in a plain install."""
    monkeypatch.setitem(sys.modules, "distributed", None)
    with pytest.raises(ImportError):
        import distributed  # noqa: F401


@pytest.mark.parametrize("scheduler", ["tcp://127.0.0.1:9", "inproc://local",
                                       types.SimpleNamespace(scheduler_address="tcp://127.0.0.1:9")])
def test_scheduler_without_distributed_is_one_line_naming_the_extra(without_distributed, tmp_path, scheduler):
    out = tmp_path / "out"
    with pytest.raises(cluster.DistributedMissingError) as info:
        run_sweep("rodbreak.experiments.protocols:run_point", grid_points(twist=[0.0]), out, scheduler=scheduler)
    message = str(info.value)
    assert isinstance(info.value, ParameterError) and isinstance(info.value, cluster.SchedulerError)
    assert "\n" not in message
    assert 'pip install "rodbreak[distributed]"' in message and "dask.distributed" in message
    assert not out.exists()                        # refused before the folder is touched


def test_a_bad_scheduler_object_is_still_a_type_error_without_distributed(without_distributed, tmp_path):
    with pytest.raises(cluster.SchedulerError, match="scheduler must be an address") as info:
        run_sweep("rodbreak.experiments.protocols:run_point", grid_points(twist=[0.0]), tmp_path / "out", scheduler=42)
    assert not isinstance(info.value, cluster.DistributedMissingError)


def test_cli_scheduler_without_distributed_exits_2_with_one_line(without_distributed, tmp_path, capfd):
    config = tmp_path / "sweep.toml"
    config.write_text('[grid]\nend_distance = ["19cm"]\n[fixed]\nfracture_model = "paper"\nn_elements = 50\n')
    capfd.readouterr()
    code = cli.main(["sweep", str(config), "--out", str(tmp_path / "out"), "--scheduler", "tcp://127.0.0.1:9"])
    err = capfd.readouterr().err.splitlines()
    errors = [line for line in err if line.startswith("rodbreak: error")]
    assert code == 2, err
    assert len(errors) == 1 and err[-1] == errors[0], err     # (a first run may say it compiles first)
    assert 'pip install "rodbreak[distributed]"' in errors[0]
    assert not (tmp_path / "out").exists()


def test_with_distributed_installed_an_address_is_accepted():
    pytest.importorskip("distributed")
    assert cluster.check_scheduler(" tcp://127.0.0.1:8786 ") == "tcp://127.0.0.1:8786"
    assert cluster.require_distributed().Client is sys.modules["distributed"].Client


def test_the_packages_a_user_names_are_attributes_of_rodbreak():
    """The layout's layers keep the names the README and the docs use (rodbreak.io, rodbreak.cascade, ...)."""
    import rodbreak

    for name, origin in rodbreak._SUBMODULES.items():
        module = getattr(rodbreak, name)
        assert module.__name__ == "rodbreak" + origin, name
    from rodbreak import io, movie, sweep  # noqa: F401 (the README's imports)
    assert io.save_trajectory.__module__ == "rodbreak.output.io.hdf5"
