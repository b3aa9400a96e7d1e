"""Where the curated road surfaces are found: a user's ``./roads`` folder, then the package.

The curated surfaces ship as package data in ``contactsim/data/roads/`` (``<name>.npz`` with
a ``<name>.json`` summary, and the licence of the measured data), found with
:mod:`importlib.resources`, so they work from a wheel as from a source checkout. A
``roads/`` folder in the current directory is searched first: a surface there overrides a
shipped one of the same name, and its other surfaces are added to the names.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

__all__ = ["package_roads_dir", "curated_dir", "curated_names", "find_curated", "CURATED_SUFFIXES"]

#: Suffixes of the data files of curated surfaces (a ``_``-prefixed stem is not listed).
CURATED_SUFFIXES = (".npz", ".h5")


def package_roads_dir() -> Path:
    """The folder of the shipped curated surfaces, ``contactsim/data/roads`` (package data).

    Returns
    -------
    pathlib.Path
        Its location on the file system (wheel, editable or source installs). It exists
        unless the package was installed without its data.
    """
    return Path(str(resources.files("contactsim") / "data" / "roads"))


def curated_dir(cwd: str | Path | None = None) -> list[Path]:
    """Folders searched for curated surfaces, in order: ``<cwd>/roads`` if it exists, then
    :func:`package_roads_dir`.

    Parameters
    ----------
    cwd : path, optional
        Directory whose ``roads/`` folder is searched first (default: the current one).

    Returns
    -------
    list of pathlib.Path
        The existing folders, each once.
    """
    here = Path.cwd() if cwd is None else Path(cwd)
    out: list[Path] = []
    for d in (here / "roads", package_roads_dir()):
        if d.is_dir() and d.resolve() not in [o.resolve() for o in out]:
            out.append(d)
    return out


def curated_names(cwd: str | Path | None = None) -> list[str]:
    """Sorted names of the curated surfaces in the folders of :func:`curated_dir`."""
    names: set[str] = set()
    for d in curated_dir(cwd):
        for f in d.iterdir():
            if f.suffix in CURATED_SUFFIXES and f.is_file() and not f.name.startswith("_"):
                names.add(f.stem)
    return sorted(names)


def find_curated(name: str, cwd: str | Path | None = None) -> Path | None:
    """Data file of curated surface ``name`` (``'dac-0-11'`` or ``'roads/dac-0-11'``).

    The first folder of :func:`curated_dir` holding ``<name>.npz`` (or ``.h5``) wins, so a
    user's ``./roads/<name>.npz`` overrides the shipped one. None if there is none (or the
    name holds a path separator).
    """
    stem = name[len("roads/") :] if name.startswith("roads/") else name
    if "/" in stem or "\\" in stem or not stem:
        return None
    for d in curated_dir(cwd):
        for suf in CURATED_SUFFIXES:
            f = d / f"{stem}{suf}"
            if f.is_file():
                return f
    return None
