"""Where the committed input data live: ``data/`` at the top of the repository (the
working directory's ``data/`` first, so ``make reports`` run from the repository root
reads its own checkout), and the report's data files in it."""
from __future__ import annotations

import functools
import pathlib
import tomllib

__all__ = ["data_root", "data_file", "report_config"]

_REPO = pathlib.Path(__file__).resolve().parents[2]


def data_root() -> pathlib.Path:
    """The committed ``data/`` directory: ``./data`` when it holds the report's data
    files, else the one next to the package."""
    here = pathlib.Path.cwd() / "data"
    if (here / "report" / "profiles.toml").is_file():
        return here
    return _REPO / "data"


def data_file(*parts: str) -> pathlib.Path:
    """``data_root() / parts`` (``FileNotFoundError`` naming the path if missing)."""
    p = data_root().joinpath(*parts)
    if not p.exists():
        raise FileNotFoundError(f"missing data file {p}")
    return p


@functools.lru_cache(maxsize=None)
def _read(path: str) -> dict:
    with open(path, "rb") as f:
        return tomllib.load(f)


def report_config(name: str) -> dict:
    """``data/report/<name>.toml`` read (cached per path)."""
    return _read(str(data_file("report", f"{name}.toml")))
