"""Tables as the command line writes them (sweep.csv, modes.csv), read into columns of
NumPy arrays: a column of numbers is a float array (an empty field is NaN), any other
a list of strings."""

from __future__ import annotations

import csv
import io
import math
from typing import Dict, List, Union

import numpy as np

Column = Union[np.ndarray, List[str]]


def _number(field: str) -> float:
    if field == "":
        return math.nan
    return float(field)


def columns(text: str) -> Dict[str, Column]:
    """The columns of a CSV text with a header line, in its order."""
    rows = list(csv.reader(io.StringIO(text)))
    if not rows:
        return {}
    header, body = rows[0], rows[1:]
    out: Dict[str, Column] = {}
    for i, name in enumerate(header):
        fields = [r[i] if i < len(r) else "" for r in body]
        try:
            out[name] = np.array([_number(f) for f in fields], dtype=float)
        except ValueError:
            out[name] = fields
    return out


def to_pandas(cols: Dict[str, Column]):
    """A pandas DataFrame of the columns (pandas must be installed)."""
    try:
        import pandas as pd
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError(
            "to_pandas() needs pandas: pip install pandas (or agritrain[pandas])"
        ) from e
    return pd.DataFrame({k: v for k, v in cols.items()})
