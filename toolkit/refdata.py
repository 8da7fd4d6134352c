"""Reference data with provenance: thesis tables, stated numbers, digitised curves.

Every file under ``data/`` opens with provenance lines ``# key: value`` (a line
that starts with ``#`` and no ``key:`` continues the previous value), followed
by an ordinary CSV table. This module reads them, refuses files whose
provenance is incomplete, and knows which thesis figures still lack digitised
curves (``data/README.md`` lists the figures; ``data/curves/`` holds what has
been digitised).
"""

from __future__ import annotations

import difflib
import functools
import io
import math
import os
import re
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from cdmelt.toolkit.errors import ConfigError

DATA_DIR_ENV = "CDMELT_DATA_DIR"
TABLE_KEYS = ("title", "source", "units", "uncertainty")
LOCATION_KEYS = ("section", "table", "tables")
CURVE_KEYS = ("source", "figure", "digitiser", "uncertainty", "x_unit", "y_unit")
STATED_KINDS = ("stated_result", "stated_input", "design_figure")

_KEY_LINE = re.compile(r"^# (\w+):\s?(.*)$")
_FIGURE_ID = re.compile(r"^\d+\.\d+$")
_README_FIGURE = re.compile(r"^- Figure (\d+\.\d+)\b")
_MISSING_HEADING = "Thesis figures without digitised data"


@dataclass(frozen=True)
class StatedValue:
    """One number the thesis states in its text, or a public design figure.

    ``uncertainty`` is the ± value the source gives, or None; ``section`` is
    the thesis section (or the design document); ``kind`` is one of
    ``STATED_KINDS``; ``summary`` paraphrases what the number means.
    """

    key: str
    value: float
    unit: str
    uncertainty: float | None
    section: str
    kind: str
    source: str
    summary: str = ""


def data_dir() -> Path:
    """Folder of the reference data.

    ``$CDMELT_DATA_DIR`` when set, else the ``data`` folder beside the
    ``toolkit`` package.

    Raises
    ------
    ConfigError
        If that folder does not exist.
    """
    configured = os.environ.get(DATA_DIR_ENV)
    directory = Path(configured) if configured else Path(__file__).resolve().parent.parent / "data"
    if not directory.is_dir():
        origin = f"${DATA_DIR_ENV}" if configured else "the folder beside the toolkit package"
        raise ConfigError(
            f"reference data folder {directory} (from {origin}) does not exist; "
            f"set {DATA_DIR_ENV} to the cdmelt data folder"
        )
    return directory


def _resolve(path: str | os.PathLike) -> Path:
    """The path as given if it exists, else a relative path taken inside ``data_dir()``."""
    candidate = Path(path)
    if not candidate.exists() and not candidate.is_absolute():
        candidate = data_dir() / candidate
    if not candidate.is_file():
        raise ConfigError(f"reference data file {path} not found (looked for {candidate})")
    return candidate


def _split_header(path: Path) -> tuple[dict[str, str], str]:
    """Provenance dictionary and the CSV text after it."""
    provenance: dict[str, str] = {}
    lines = path.read_text(encoding="utf-8").splitlines(keepends=True)
    last_key = None
    n_header = 0
    for line in lines:
        if not line.startswith("#"):
            break
        n_header += 1
        match = _KEY_LINE.match(line.rstrip("\n"))
        if match:
            key, value = match.groups()
            if key in provenance:
                raise ConfigError(f"{path}: provenance key '{key}' appears twice")
            provenance[key] = value.strip()
            last_key = key
        elif last_key is None:
            raise ConfigError(f"{path}: header line {n_header} is not in '# key: value' form")
        else:
            continued = line.lstrip("#").strip()
            provenance[last_key] = f"{provenance[last_key]} {continued}".strip()
    return provenance, "".join(lines[n_header:])


def _require(path: Path, provenance: dict[str, str], keys: tuple[str, ...]) -> None:
    missing = [key for key in keys if not provenance.get(key)]
    if missing:
        raise ConfigError(
            f"{path}: provenance header lacks {', '.join(missing)}; "
            f"required: {', '.join(keys)}"
        )


def read_table(path: str | os.PathLike, **read_csv_options) -> tuple[pd.DataFrame, dict[str, str]]:
    """Read a reference table and its provenance header.

    Parameters
    ----------
    path
        File to read; a relative path that does not exist as given is looked
        up inside ``data_dir()``.
    **read_csv_options
        Passed on to ``pandas.read_csv`` (e.g. ``dtype=str``).

    Returns
    -------
    table, provenance
        The CSV rows after the header, and the header as ``{key: value}``.

    Raises
    ------
    ConfigError
        If the file is missing, has no table, or its header lacks one of
        ``TABLE_KEYS`` or all of ``LOCATION_KEYS``.
    """
    resolved = _resolve(path)
    provenance, body = _split_header(resolved)
    _require(resolved, provenance, TABLE_KEYS)
    if not any(provenance.get(key) for key in LOCATION_KEYS):
        raise ConfigError(
            f"{resolved}: provenance header lacks a location; give one of {', '.join(LOCATION_KEYS)}"
        )
    if not body.strip():
        raise ConfigError(f"{resolved}: no CSV table after the provenance header")
    return pd.read_csv(io.StringIO(body), **read_csv_options), provenance


def materials_table() -> pd.DataFrame:
    """The constant material property sets of ``data/materials.csv``."""
    return read_table(data_dir() / "materials.csv")[0]


def _optional_float(text: str) -> float | None:
    return float(text) if text.strip() else None


@functools.lru_cache(maxsize=4)
def _stated_values(directory: Path) -> dict[str, StatedValue]:
    path = directory / "stated_results.csv"
    table, _ = read_table(path, dtype=str, keep_default_na=False)
    values: dict[str, StatedValue] = {}
    for row in table.itertuples(index=False):
        if row.key in values:
            raise ConfigError(f"{path}: key '{row.key}' appears twice")
        if row.kind not in STATED_KINDS:
            raise ConfigError(
                f"{path}: key '{row.key}' has kind '{row.kind}'; allowed: {', '.join(STATED_KINDS)}"
            )
        try:
            value, uncertainty = float(row.value), _optional_float(row.uncertainty)
        except ValueError as error:
            raise ConfigError(f"{path}: key '{row.key}' has a value that is not a number ({error})") from None
        values[row.key] = StatedValue(
            key=row.key, value=value, unit=row.unit, uncertainty=uncertainty,
            section=row.section, kind=row.kind, source=row.source, summary=row.quote_summary,
        )
    return values


def stated_keys() -> list[str]:
    """All keys of ``data/stated_results.csv``, in file order."""
    return list(_stated_values(data_dir()))


def stated(key: str) -> StatedValue:
    """A number the thesis states (or a design figure), by key.

    Raises
    ------
    ConfigError
        If ``key`` is not in ``data/stated_results.csv``; the message names
        the closest keys.
    """
    values = _stated_values(data_dir())
    if key not in values:
        close = difflib.get_close_matches(key, values, n=3)
        hint = f"; closest: {', '.join(close)}" if close else ""
        raise ConfigError(f"no stated value '{key}' in stated_results.csv{hint}")
    return values[key]


def read_curve(path: str | os.PathLike) -> tuple[pd.DataFrame, dict[str, str]]:
    """Read one digitised curve of a thesis figure.

    The file carries a provenance header with ``CURVE_KEYS`` (``figure`` as
    in the thesis, e.g. ``4.2``), is named ``fig<chapter>_<number>_<curve>.csv``
    to match that figure, and has exactly the columns ``x`` and ``y`` holding
    finite numbers in ``x_unit`` and ``y_unit``.

    Returns
    -------
    curve, provenance
        Columns ``x`` and ``y`` as floats, and the header as ``{key: value}``.

    Raises
    ------
    ConfigError
        If a header key is missing, the figure is malformed or disagrees with
        the file name, or the columns are not finite numbers named x and y.
    """
    resolved = _resolve(path)
    provenance, body = _split_header(resolved)
    _require(resolved, provenance, CURVE_KEYS)
    figure = provenance["figure"]
    if not _FIGURE_ID.match(figure):
        raise ConfigError(f"{resolved}: figure '{figure}' should be written like 4.2")
    prefix = "fig" + figure.replace(".", "_") + "_"
    if not resolved.name.startswith(prefix):
        raise ConfigError(f"{resolved}: a curve of figure {figure} should be named {prefix}<curve>.csv")
    try:
        curve = pd.read_csv(io.StringIO(body), dtype=float)
    except (ValueError, pd.errors.EmptyDataError) as error:
        raise ConfigError(f"{resolved}: columns x and y must hold numbers ({error})") from None
    if list(curve.columns) != ["x", "y"]:
        raise ConfigError(f"{resolved}: columns are {list(curve.columns)}; expected exactly x,y")
    if curve.empty or not all(math.isfinite(v) for v in curve.to_numpy().ravel()):
        raise ConfigError(f"{resolved}: the curve needs at least one point and only finite values")
    return curve, provenance


def available_curves() -> list[Path]:
    """Digitised curve files present in ``data/curves/``, sorted by name."""
    return sorted((data_dir() / "curves").glob("*.csv"))


def listed_figures() -> list[str]:
    """Thesis figures that ``data/README.md`` lists as needing digitised data."""
    readme = data_dir() / "README.md"
    if not readme.is_file():
        raise ConfigError(f"{readme} not found: it lists the thesis figures that lack digitised data")
    figures, inside = [], False
    for line in readme.read_text(encoding="utf-8").splitlines():
        if line.startswith("#"):
            inside = line.lstrip("#").strip() == _MISSING_HEADING
        elif inside and (match := _README_FIGURE.match(line)):
            figures.append(match.group(1))
    if not figures:
        raise ConfigError(f"{readme}: no '- Figure N.M' lines under the heading '{_MISSING_HEADING}'")
    return figures


def missing_figures() -> list[str]:
    """Figures listed in ``data/README.md`` for which no curve file exists yet."""
    digitised = {read_curve(path)[1]["figure"] for path in available_curves()}
    return [figure for figure in listed_figures() if figure not in digitised]
