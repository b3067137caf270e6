# SPDX-License-Identifier: BSD-3-Clause
"""Atomic file writes: a result file is either the old one or the complete new one, never half.

Every writer here writes to a temporary file in the destination's own folder (a rename is
only atomic within one file system), flushes and fsyncs it, then ``os.replace``s it over the
destination and fsyncs the folder, so that the rename itself survives a power cut.  A
process killed in the middle (SIGKILL, a segfault, the OOM killer) leaves at most a
``.NAME.PID.tmp`` file, which :func:`remove_temporaries` clears; readers never see it,
because they look for ``NAME``.

Used by the neighbourhood run, sweep, metrics and plot writers.
"""
import contextlib
import json
import os
from pathlib import Path

TMP_SUFFIX = ".tmp"


def _temporary_for(path):
    # Hidden and named after the writer's pid: two processes writing the same
    # destination never share a temporary, and a leftover one is recognisable.
    return path.with_name(f".{path.name}.{os.getpid()}{TMP_SUFFIX}")


def _fsync_dir(folder):
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:  # a folder that cannot be opened (some file systems): the rename still happened
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


@contextlib.contextmanager
def replacing(path, mode="w", encoding="utf-8", newline=None):
    """Open a temporary file for ``path``; on a clean exit it replaces ``path``.

    If the block raises, the temporary is removed and ``path`` is left as it was.
    ``mode`` is "w" (text) or "wb" (bytes).
    """
    path = Path(path)
    tmp = _temporary_for(path)
    kwargs = {} if "b" in mode else {"encoding": encoding, "newline": newline}
    try:
        with open(tmp, mode, **kwargs) as f:
            yield f
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
    _fsync_dir(path.parent)


def write_bytes(path, data):
    """Write ``data`` (bytes) to ``path`` atomically."""
    with replacing(path, "wb") as f:
        f.write(data)
    return Path(path)


def write_text(path, text, encoding="utf-8"):
    """Write ``text`` to ``path`` atomically."""
    with replacing(path, "w", encoding=encoding) as f:
        f.write(text)
    return Path(path)


def write_json(path, obj, indent=2):
    """Write ``obj`` as JSON (with a final newline) to ``path`` atomically.

    The text is produced before the file is opened, so an object that cannot be written as
    JSON leaves no trace.
    """
    return write_text(path, json.dumps(obj, indent=indent) + "\n")


def save_npz(path, compressed=True, **arrays):
    """``numpy.savez[_compressed](path, **arrays)``, atomically; ``numpy.load`` reads it.

    Compressed at zlib level 1, not numpy's 6: a run's time series is mostly floats that
    deflate barely compresses at any level (20.2 MB against 20.0 MB for 3 days of the
    neighbourhood), and level 1 takes 0.65 s of CPU where level 6 takes 0.91 s."""
    import zipfile

    import numpy as np

    method = zipfile.ZIP_DEFLATED if compressed else zipfile.ZIP_STORED
    with replacing(path, "wb") as f:
        with zipfile.ZipFile(f, "w", method, compresslevel=1 if compressed else None) as zf:
            for name, value in arrays.items():
                with zf.open(f"{name}.npy", "w", force_zip64=True) as member:
                    np.lib.format.write_array(member, np.asanyarray(value), allow_pickle=False)
    return Path(path)


def savefig(fig, path, **kwargs):
    """``fig.savefig(path, **kwargs)``, atomically; the format comes from ``path``'s suffix."""
    path = Path(path)
    kwargs.setdefault("format", path.suffix.lstrip(".").lower() or "png")
    with replacing(path, "wb") as f:
        fig.savefig(f, **kwargs)
    return path


def _pid_alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # alive, but someone else's
        return True
    return True


def remove_temporaries(folder):
    """Remove the temporaries that dead writers left in ``folder``; returns how many.

    A temporary whose writer (the pid in its name) still runs is left alone.
    """
    n = 0
    for p in Path(folder).glob(f".*{TMP_SUFFIX}"):
        pid = p.name[: -len(TMP_SUFFIX)].rpartition(".")[2]
        if pid.isdigit() and int(pid) != os.getpid() and _pid_alive(int(pid)):
            continue
        with contextlib.suppress(OSError):
            p.unlink()
            n += 1
    return n


__all__ = ["replacing", "write_bytes", "write_text", "write_json", "save_npz", "savefig",
           "remove_temporaries"]
