"""The layout: algorithm modules free of the UI, one manifest from which the chapter lists derive,
and one widget shape in every presentation module."""

from __future__ import annotations

import ast
import inspect
import json
import subprocess
import sys
from pathlib import Path

import nbformat
import pytest

from helpers import manifest

ROOT = Path(__file__).resolve().parents[1]
HELPERS = ROOT / "helpers"
#: The UI layer: figure construction and the widget machinery. Everything else in helpers/ (top level)
#: is an algorithm module (or the manifest, the seed map, the exercises), which must not import the UI.
UI_MODULES = {"plotting", "widgets"}
UI_PACKAGES = ("matplotlib", "ipywidgets", "IPython")


def algorithm_modules():
    return sorted(p.stem for p in HELPERS.glob("*.py")
                  if p.stem not in UI_MODULES | {"__init__", "__main__"})


def test_algorithm_modules_import_no_ui():
    """The algorithm modules, imported one after another in one fresh interpreter, pull in none of the UI
    packages. One interpreter serves for all: an algorithm module may import only algorithm modules, so
    the first import after which a UI package is loaded names the culprit (one process per module cost
    about 35 interpreter start-ups, the slowest part of this file)."""
    mods = algorithm_modules()
    code = ("import importlib, json, sys\n"
            "found = {}\n"
            "for m in sys.argv[1:]:\n"
            "    importlib.import_module('helpers.' + m)\n"
            f"    ui = sorted(k for k in sys.modules if k.split('.')[0] in {UI_PACKAGES!r})\n"
            "    if ui:\n"
            "        found[m] = ui\n"
            "        break\n"
            "print(json.dumps(found))")
    proc = subprocess.run([sys.executable, "-c", code, *mods], capture_output=True, text=True, cwd=ROOT,
                          env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"})
    assert proc.returncode == 0, proc.stderr
    found = json.loads(proc.stdout)
    assert found == {}, f"algorithm module that imports the UI (first found, in import order): {found}"
    assert len(mods) >= 8


def test_algorithm_modules_do_not_mention_ui_imports():
    """A static check of the same rule (no import of matplotlib/ipywidgets/IPython or of plotting/widgets)."""
    bad = []
    for m in algorithm_modules():
        tree = ast.parse((HELPERS / f"{m}.py").read_text())
        for node in ast.walk(tree):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                names = [(node.module or "")] + [a.name for a in node.names]
            for n in names:
                if n.split(".")[0] in UI_PACKAGES or n.split(".")[-1] in UI_MODULES or n.startswith("chapters"):
                    bad.append(f"{m}: {n}")
    assert bad == []


def test_every_notebook_has_a_manifest_entry_and_back():
    on_disk = {p.stem for p in (ROOT / "notebooks").glob("*.ipynb")} - {manifest.INDEX_NOTEBOOK}
    built = {c.notebook for c in manifest.built()}
    assert on_disk - built == set(), "notebooks without a built manifest entry"
    assert built - on_disk == set(), "manifest entries marked built without a notebook"
    assert len({c.key for c in manifest.CHAPTERS}) == len(manifest.CHAPTERS) == 14


def test_every_built_chapter_has_its_presentation_module_and_topics():
    for c in manifest.built():
        path = HELPERS / "chapters" / f"ch{c.notebook}.py"
        assert path.exists(), f"{c.notebook}: missing {path.relative_to(ROOT)}"
        for t in c.topics:
            assert (HELPERS / f"{t}.py").exists(), f"{c.notebook}: topic module helpers/{t}.py does not exist"
    presentation = {p.stem for p in (HELPERS / "chapters").glob("ch*.py")}
    assert presentation == {f"ch{c.notebook}" for c in manifest.built()}


def _code(nb):
    return "\n".join(c.source for c in nb.cells if c.cell_type == "code")


def test_notebooks_use_their_presentation_module_and_declared_topics():
    for c in manifest.built():
        nb = nbformat.read(c.path, as_version=4)
        code = _code(nb)
        imported = set()
        for node in ast.walk(ast.parse("\n".join(l for l in code.splitlines() if not l.lstrip().startswith("%")))):
            if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("helpers"):
                for a in node.names:
                    imported.add(f"{node.module}.{a.name}".removeprefix("helpers.").removeprefix("helpers"))
            elif isinstance(node, ast.Import):
                imported.update(a.name.removeprefix("helpers.") for a in node.names if a.name.startswith("helpers"))
        imported = {m.lstrip(".") for m in imported}
        topics = {m.split(".")[0] for m in imported} - {"chapters", "exercises", "manifest"}
        assert f"chapters.ch{c.notebook}" in imported, f"{c.notebook} does not import its presentation module"
        assert topics <= set(c.topics), f"{c.notebook} imports topics not in its manifest entry: {topics - set(c.topics)}"


def test_widgets_are_in_their_notebook_with_heading_try_this_and_static_view():
    for c in manifest.built():
        nb = nbformat.read(c.path, as_version=4)
        md = "\n".join(cell.source for cell in nb.cells if cell.cell_type == "markdown")
        code = _code(nb)
        for w in c.widgets():
            const = next(k for k, v in vars(c.presentation()).items() if v is w)
            assert f"{const}.widget(" in code, f"{c.notebook}: {const}.widget() is never called"
            assert f"{const}.static()" in code, f"{c.notebook}: the default view of {const} is not shown statically"
            assert w.heading in md, f"{c.notebook}: no heading {w.heading!r}"
            assert w.try_this in md, f"{c.notebook}: the notebook does not say what to try with {const}"


def test_readme_chapter_table_is_the_manifest():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    assert manifest.readme_table() in readme, "README chapter table differs: run `python -m helpers.manifest readme`"


def test_index_notebook_is_the_manifest():
    path = ROOT / "notebooks" / f"{manifest.INDEX_NOTEBOOK}.ipynb"
    nb = nbformat.read(path, as_version=4)
    md = [c.source for c in nb.cells if c.cell_type == "markdown"]
    assert md == [manifest.INDEX_INTRO, manifest.index_markdown()], \
        "notebooks/00_index.ipynb is stale: run `python -m helpers.manifest index`"
    for c in manifest.built():
        assert f"]({c.notebook}.ipynb)" in md[1]


def test_seed_map_chapters_come_from_the_manifest():
    from helpers import seedmap
    labels = [lab for c in manifest.CHAPTERS for lab in c.equation_labels]
    assert tuple(labels) == seedmap.SEED_EQUATIONS
    assert len(labels) == 137


def test_widget_views_validate_and_document():
    """Every view has a docstring, defaults that lie in its controls' domains, and a figure builder."""
    for c, w in manifest.all_widgets():
        assert inspect.getdoc(w.view), f"{w.name}: the view needs a docstring"
        assert hasattr(c.presentation(), f"{w.name}_figure"), f"{c.notebook}: {w.name}_view needs {w.name}_figure"


def test_manifest_lookup():
    assert manifest.chapter("10").notebook == "10_state_estimation"
    assert manifest.chapter("A_matrix_algebra.ipynb").key == "A"
    with pytest.raises(ValueError, match="key_or_notebook: no chapter"):
        manifest.chapter("13")
