# SPDX-License-Identifier: BSD-3-Clause
"""The profiles table of a scenario folder, in its two files: the one place that reads and writes them.

``profiles.bin`` is what the C plant reads block by block (csrc/models/neighborhood/scenario.c
holds the same layout): the 8 bytes ``PCPROF01``, the byte offset of the data as a
little-endian uint64, the header line of the CSV (column names, comma-separated, ``\\n``)
followed by spaces up to a multiple of 8 bytes, then the rows as little-endian float64,
row-major.  A year of the neighbourhood is 0.7 GB of doubles there against 1 GB of text,
written in a second rather than half a minute, and the plant never holds more than a day of it.

``profiles.csv`` is the same table as text (17 significant digits, so every double reads back
exactly): the input of the Modelica model's table reader, and readable by anyone.  A folder
may have either or both; when both exist they were written from the same rows.
"""
import hashlib
import os
import struct
import tempfile
from pathlib import Path

import numpy as np

MAGIC = b"PCPROF01"
BIN = "profiles.bin"
CSV = "profiles.csv"
_PREFIX = 16


class ProfilesWriter:
    """Write a table chunk by chunk (rows appended in order) into profiles.bin and, if asked,
    profiles.csv, each through a temporary file renamed into place by :meth:`close`."""

    def __init__(self, folder, names, csv=True):
        self.folder = Path(folder)
        self.names = list(names)
        self._files = []
        header = (",".join(self.names) + "\n").encode("ascii")
        pad = (-(_PREFIX + len(header))) % 8
        header = header + b" " * pad  # after the line, so that it reads as the CSV's header
        self._bin = self._open(BIN, "wb")
        self._bin.write(MAGIC + struct.pack("<Q", _PREFIX + len(header)) + header)
        self._csv = self._open(CSV, "w") if csv else None
        if self._csv is not None:
            self._csv.write(",".join(self.names) + "\n")
        self.rows = 0

    def _open(self, name, mode):
        fd, tmp = tempfile.mkstemp(dir=self.folder, prefix=name + ".", suffix=".tmp")
        _publish_mode(fd)
        fh = os.fdopen(fd, mode, **({} if "b" in mode else {"encoding": "utf-8", "newline": ""}))
        self._files.append((fh, tmp, self.folder / name))
        return fh

    def append(self, data):
        data = np.asarray(data, dtype=np.float64)
        if data.ndim != 2 or data.shape[1] != len(self.names):
            raise ValueError(f"profiles: a chunk of shape {data.shape}, expected (rows, {len(self.names)})")
        self._bin.write(np.ascontiguousarray(data, dtype="<f8").tobytes())
        if self._csv is not None:
            np.savetxt(self._csv, data, fmt="%.17g", delimiter=",")
        self.rows += data.shape[0]

    def close(self):
        for fh, tmp, final in self._files:
            fh.flush()
            os.fsync(fh.fileno())
            fh.close()
            os.replace(tmp, final)
        self._files = []

    def abort(self):
        for fh, tmp, _ in self._files:
            fh.close()
            if os.path.exists(tmp):
                os.unlink(tmp)
        self._files = []

    def __enter__(self):
        return self

    def __exit__(self, kind, value, tb):
        if kind is None:
            self.close()
        else:
            self.abort()


def _publish_mode(fd):
    """Give a file from mkstemp (0600) the mode of any other output here: 0666 less the umask.
    The umask can only be read by setting it, so it is set back at once."""
    mask = os.umask(0)
    os.umask(mask)
    os.fchmod(fd, 0o666 & ~mask)


_DIGESTS = {}  # (path, inode, size, mtime_ns, ctime_ns) -> digest: a file is hashed once per process


def digest(path):
    """``"sha256:<hex>"`` of a file's bytes, read in blocks.  Memoised on the file's inode,
    size and times, so a scenario read by many runs in one process is hashed once."""
    st = os.stat(path)
    memo = (str(Path(path).resolve()), st.st_ino, st.st_size, st.st_mtime_ns, st.st_ctime_ns)
    if memo not in _DIGESTS:
        h = hashlib.sha256()
        with open(path, "rb") as fh:
            for block in iter(lambda: fh.read(1 << 20), b""):
                h.update(block)
        _DIGESTS[memo] = "sha256:" + h.hexdigest()
    return _DIGESTS[memo]


def file_record(folder, name):
    """What scenario.json records of one profiles file: its size and digest."""
    path = Path(folder) / name
    return {"bytes": os.path.getsize(path), "sha256": digest(path)}


def verify(folder, recorded):
    """Why the profiles files of ``folder`` are not the ones ``recorded`` ({name: file_record}),
    or "" when each recorded file is there with its size and digest.  A profiles file that is
    present but not recorded counts as a mismatch too: nothing vouches for its content."""
    d = Path(folder)
    if not isinstance(recorded, dict) or not recorded:
        return "scenario.json records no digest of its profiles (written by an older pyctrl)"
    for name in (BIN, CSV):
        path = d / name
        rec = recorded.get(name)
        if rec is None:
            if path.is_file():
                return f"{name} is there but scenario.json records no digest of it"
            continue
        if not path.is_file():
            return f"{name} is missing"
        size = os.path.getsize(path)
        if not isinstance(rec, dict) or size != rec.get("bytes"):
            return f"{name} has {size} bytes, scenario.json records {rec.get('bytes') if isinstance(rec, dict) else rec!r}"
        got = digest(path)
        if got != rec.get("sha256"):
            return f"{name} has content {got[:15]}..., scenario.json records {str(rec.get('sha256'))[:15]}..."
    return ""


def _bin_header(path):
    with open(path, "rb") as fh:
        prefix = fh.read(_PREFIX)
        if len(prefix) != _PREFIX or prefix[:8] != MAGIC:
            raise ValueError(f"{path}: not a profiles file (it does not start with {MAGIC.decode()})")
        offset = struct.unpack("<Q", prefix[8:])[0]
        if offset <= _PREFIX or offset % 8 or offset > (1 << 20):
            raise ValueError(f"{path}: its data offset {offset} is not valid")
        names = fh.read(offset - _PREFIX).decode("ascii").split("\n")[0].split(",")
    size = os.path.getsize(path) - offset
    if size % (8 * len(names)):
        raise ValueError(f"{path}: {size} bytes of rows is not a whole number of rows of {len(names)} doubles")
    return names, offset, size // (8 * len(names))


def names(folder):
    """The column names of a folder's profiles (profiles.bin, else profiles.csv)."""
    d = Path(folder)
    if (d / BIN).is_file():
        return _bin_header(d / BIN)[0]
    with open(d / CSV, encoding="utf-8") as fh:
        return fh.readline().strip().split(",")


def read(folder, columns=None, mmap=False):
    """(names, data) of a folder's profiles, profiles.bin if present, else profiles.csv;
    ``columns``: only these (by name, in that order).  ``mmap``: all columns of profiles.bin
    as a read-only memory map (pages are read when touched), else an array in memory.
    FileNotFoundError when the folder has neither file."""
    d = Path(folder)
    if (d / BIN).is_file():
        all_names, offset, rows = _bin_header(d / BIN)
        table = np.memmap(d / BIN, dtype="<f8", mode="r", offset=offset, shape=(rows, len(all_names)))
        if columns is None:
            return all_names, (table if mmap else np.array(table, dtype=np.float64))
        del table
        idx = _indices(d / BIN, all_names, columns)
        # A block of rows at a time: a few columns of a year must not bring the whole file in.
        out = np.empty((rows, len(idx)), dtype=np.float64)
        block = 44640
        with open(d / BIN, "rb") as fh:
            fh.seek(offset)
            for r in range(0, rows, block):
                n = min(block, rows - r)
                chunk = np.fromfile(fh, dtype="<f8", count=n * len(all_names)).reshape(n, len(all_names))
                out[r:r + n] = chunk[:, idx]
        return list(columns), out
    if not (d / CSV).is_file():
        raise FileNotFoundError(f"{d} has neither {BIN} nor {CSV} (write one with `pyctrl neighborhood scenario`)")
    all_names = names(d)
    if columns is None:
        with open(d / CSV, encoding="utf-8") as fh:
            fh.readline()
            return all_names, np.loadtxt(fh, delimiter=",", ndmin=2)
    idx = _indices(d / CSV, all_names, columns)
    data = np.loadtxt(d / CSV, delimiter=",", skiprows=1, ndmin=2, usecols=idx)
    return list(columns), data.reshape(-1, len(idx))


def _indices(path, all_names, columns):
    col = {n: i for i, n in enumerate(all_names)}
    missing = [c for c in columns if c not in col]
    if missing:
        raise ValueError(f"{path}: missing column(s) {', '.join(missing[:5])}")
    return [col[c] for c in columns]


def ensure_csv(folder, chunk_rows=44640):
    """Write profiles.csv from profiles.bin if the folder lacks it (the Modelica tables read text)."""
    d = Path(folder)
    if (d / CSV).is_file():
        return d / CSV
    all_names, offset, rows = _bin_header(d / BIN)
    table = np.memmap(d / BIN, dtype="<f8", mode="r", offset=offset, shape=(rows, len(all_names)))
    fd, tmp = tempfile.mkstemp(dir=d, prefix=CSV + ".", suffix=".tmp")
    _publish_mode(fd)
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="") as fh:
            fh.write(",".join(all_names) + "\n")
            for r in range(0, rows, chunk_rows):
                np.savetxt(fh, np.asarray(table[r:r + chunk_rows], dtype=np.float64), fmt="%.17g", delimiter=",")
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, d / CSV)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return d / CSV
