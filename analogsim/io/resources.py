"""Where shipped files live: the repository's folders when run inside a checkout,
the installed package's copies otherwise."""

from __future__ import annotations

from pathlib import Path

__all__ = ["repo_root", "patchboards_dir", "data_path"]

PACKAGE_DIR = Path(__file__).resolve().parent.parent  # analogsim/


def _is_checkout(folder: Path) -> bool:
    project = folder / "pyproject.toml"
    if not ((folder / "patchboards").is_dir() and project.is_file()):
        return False
    try:
        return 'name = "analogsim"' in project.read_text(errors="replace")
    except OSError:
        return False


def repo_root() -> Path | None:
    """The analogsim checkout in use: the one the package was imported from, or
    else the one the current folder lies in (so an installed analogsim run inside
    the repository uses the repository's own boards)."""
    cwd = Path.cwd()
    for candidate in (PACKAGE_DIR.parent, cwd, *cwd.parents):
        if _is_checkout(candidate):
            return candidate
    return None


def patchboards_dir() -> Path:
    """The folder of shipped boards and problem files: the checkout's, or the
    copies installed with the package (``analogsim/patchboards``)."""
    root = repo_root()
    if root is not None:
        return root / "patchboards"
    return PACKAGE_DIR / "patchboards"


def data_path(name: str) -> Path:
    """A file of package data (``analogsim/data/NAME``)."""
    return PACKAGE_DIR / "data" / name
