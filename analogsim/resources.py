"""Where shipped files live: the repository's folders when run inside a checkout,
the installed package's copies otherwise."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

__all__ = ["repo_root", "patchboards_dir", "data_path"]

_PACKAGE_DIR = Path(__file__).resolve().parent


def repo_root() -> Path | None:
    """The checkout this package was imported from, if it was (it has ``patchboards/``)."""
    root = _PACKAGE_DIR.parent
    if (root / "patchboards").is_dir() and (root / "pyproject.toml").is_file():
        return root
    return None


def patchboards_dir() -> Path:
    """The folder of shipped boards and problem files."""
    root = repo_root()
    if root is not None:
        return root / "patchboards"
    return Path(str(resources.files("analogsim.patchboards")))


def data_path(name: str) -> Path:
    """A file of package data (``analogsim/data/NAME``)."""
    return _PACKAGE_DIR / "data" / name
