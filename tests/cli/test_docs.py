"""Documents that are generated from code stay in step with it."""

from __future__ import annotations

from analogsim.netlist.reference import BEGIN, END, grammar_markdown

from tests.support import ROOT


def test_patchboard_format_doc_shows_the_parsers_table():
    text = (ROOT / "docs" / "patchboard-format.md").read_text()
    shown = text.split(BEGIN, 1)[1].split(END, 1)[0].strip()
    assert shown == grammar_markdown().strip()


def test_shipped_files_are_found_outside_a_checkout(tmp_path, monkeypatch):
    """Installed, the boards live in the package (analogsim/patchboards); inside a
    checkout (the package's parent, or the current folder) the checkout's are used."""
    from analogsim.io import resources

    installed = tmp_path / "site" / "analogsim"
    (installed / "patchboards").mkdir(parents=True)
    monkeypatch.setattr(resources, "PACKAGE_DIR", installed)
    monkeypatch.chdir(tmp_path)
    assert resources.repo_root() is None
    assert resources.patchboards_dir() == installed / "patchboards"
    monkeypatch.chdir(ROOT / "docs")  # inside the repository: its own boards
    assert resources.patchboards_dir() == ROOT / "patchboards"


def test_the_docs_cite_only_files_the_repository_has():
    import re

    texts = {p: p.read_text(encoding="utf-8") for p in [ROOT / "README.md", *(ROOT / "docs").glob("*.md")]}
    for path, text in texts.items():
        for target in re.findall(r"\]\(([^)#\s]+\.md)(?:#[^)]*)?\)", text):  # markdown links to documents
            assert (path.parent / target).is_file(), f"{path.name} links to {target}"
    sources = [*texts.values(), *(p.read_text(encoding="utf-8") for p in (ROOT / "analogsim").rglob("*.py")),
               *(p.read_text(encoding="utf-8") for p in (ROOT / "analogsim" / "data").glob("*.csv"))]
    for name in ("equations.md", "launch-vehicle-data.md"):  # notes outside the repository
        assert not any(name in text for text in sources), name
