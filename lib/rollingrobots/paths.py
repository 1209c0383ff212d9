"""Where the project's data live.  ``ROLLINGROBOTS_DATA`` overrides the default ``<repo>/data``."""

from __future__ import annotations

import json
import os
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[2]


def data_dir() -> Path:
    return Path(os.environ.get("ROLLINGROBOTS_DATA", REPO_ROOT / "data"))


def load_json(name: str) -> dict:
    """Load ``data/<name>`` (a JSON file); a clear error if it is missing."""
    path = data_dir() / name
    if not path.is_file():
        raise FileNotFoundError(f"data file {path} not found (set ROLLINGROBOTS_DATA to the data folder)")
    with open(path) as fh:
        return json.load(fh)


def fast_mode() -> bool:
    """True when ``ROLLINGROBOTS_FAST`` is set to 1/true: chapters and reproductions shrink grids and horizons."""
    return os.environ.get("ROLLINGROBOTS_FAST", "").strip().lower() in {"1", "true", "yes", "on"}
