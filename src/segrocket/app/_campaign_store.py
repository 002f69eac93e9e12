"""The file of a Monte-Carlo campaign (private): a ``.npz`` archive written byte for byte the
same for the same content, so that a resumed campaign produces the file of an uninterrupted
one.

Members (``numpy.load`` reads them): ``meta`` (a JSON text: format, fingerprint of the
campaign, names and widths of the columns, the dispersions), ``done`` (bool, one per
sample), ``status`` and ``message`` (text), ``p:<parameter>`` and ``m:<metric>`` (float,
shape ``(n,)`` or ``(n, width)``). The zip entries are stored uncompressed with a fixed
date, in a fixed order; the archive is written to a temporary file and moved into place,
so an interrupted write leaves the previous file.
"""

from __future__ import annotations

import json
import os
import zipfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from .._errors import DataError

__all__ = ["FORMAT", "write_archive", "read_archive"]

#: The ``format`` entry of the metadata.
FORMAT = "segrocket-monte-carlo-1"

_DATE = (1980, 1, 1, 0, 0, 0)


def write_archive(path: str | os.PathLike[str], meta: Mapping[str, Any],
                  arrays: Mapping[str, np.ndarray]) -> None:
    """Write ``meta`` (JSON) and ``arrays`` (in their order) to ``path`` atomically."""
    target = Path(path)
    tmp = target.with_name(target.name + ".partial")
    entries = {"meta": np.array(json.dumps(dict(meta), sort_keys=True)), **arrays}
    with zipfile.ZipFile(tmp, "w", compression=zipfile.ZIP_STORED) as archive:
        for key, value in entries.items():
            info = zipfile.ZipInfo(f"{key}.npy", date_time=_DATE)
            info.external_attr = 0o644 << 16
            with archive.open(info, "w", force_zip64=True) as handle:
                np.lib.format.write_array(handle, np.asanyarray(value), allow_pickle=False)
    os.replace(tmp, target)


def read_archive(path: str | os.PathLike[str]) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """``(meta, arrays)`` of a campaign file; a :class:`DataError` if it is not one."""
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {key: data[key] for key in data.files}
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as exc:
        raise DataError(f"{os.fspath(path)!r} is not a readable Monte-Carlo campaign file "
                        f"({type(exc).__name__}: {exc})") from None
    try:
        meta = json.loads(str(arrays.pop("meta")))
        ok = isinstance(meta, dict) and meta.get("format") == FORMAT
    except (KeyError, ValueError):
        ok = False
    if not ok:
        raise DataError(f"{os.fspath(path)!r} is not a segrocket Monte-Carlo campaign file "
                        f"(format {FORMAT!r})")
    return meta, arrays
