# SPDX-License-Identifier: BSD-3-Clause
"""OpenModelica for the tests and the benchmark: find omc, run a .mos script, read a result.

Where omc is looked for, in order:

1. ``PYCTRL_OMC``, the path of an omc executable;
2. ``omc`` on ``PATH`` (``tools/test.sh`` installs omc 1.26.9 into
   ``build/openmodelica`` and puts it there);
3. ``$OPENMODELICAHOME/bin/omc``.

omc finds the Modelica Standard Library only through ``OPENMODELICALIBRARY``;
:func:`environment` sets it to ``<prefix>/lib/omlibrary`` when that folder
exists beside the omc found and the variable is not set already.

Running: :func:`run_script` (script text), :func:`run_mos` (a shipped ``.mos``
file, in its folder), :func:`run_executable` (a built simulation executable
again, e.g. with ``-overrideFile``).  Reading: :func:`simulate_records` and
:func:`simulate_messages` (the Python error of a failed simulation is in
``messages``, not in ``getErrorString()``), :func:`read_result`.
"""
from __future__ import annotations

import os
import re
import shutil
import subprocess
from pathlib import Path
from typing import Dict, Iterable, List, Optional

from .errors import PyctrlError

OMC_ENV = "PYCTRL_OMC"
REQUIRE_ENV = "PYCTRL_REQUIRE_OPENMODELICA"


class OmcError(PyctrlError, RuntimeError):
    """omc failed: the message names the script and carries omc's output."""


def find_omc() -> Optional[Path]:
    """The omc executable, or None when none is found (see the module's docstring)."""
    given = os.environ.get(OMC_ENV, "").strip()
    if given:
        p = Path(given).expanduser()
        return p.resolve() if p.is_file() and os.access(p, os.X_OK) else None
    on_path = shutil.which("omc")
    if on_path:
        return Path(on_path).resolve()
    home = os.environ.get("OPENMODELICAHOME", "").strip()
    if home:
        p = Path(home).expanduser() / "bin" / "omc"
        if p.is_file() and os.access(p, os.X_OK):
            return p.resolve()
    return None


def not_found_message() -> str:
    return (f"OpenModelica's omc not found (looked at ${OMC_ENV}, omc on PATH, $OPENMODELICAHOME/bin/omc); "
            f"install it (tools/test.sh does it from ../shared/tools/openmodelica when that folder exists) "
            f"or set {OMC_ENV}")


def required() -> bool:
    """True when the run demands OpenModelica (``PYCTRL_REQUIRE_OPENMODELICA=1``, set by CI)."""
    return os.environ.get(REQUIRE_ENV, "").strip() not in ("", "0")


def environment(omc: Path, base: Optional[Dict[str, str]] = None) -> Dict[str, str]:
    """Environment for running omc: ``base`` (default os.environ) plus OPENMODELICALIBRARY if it can be found."""
    env = dict(os.environ if base is None else base)
    lib = omc.parent.parent / "lib" / "omlibrary"
    if not env.get("OPENMODELICALIBRARY") and lib.is_dir():
        env["OPENMODELICALIBRARY"] = str(lib)
    return env


def has_library(omc: Path, name: str, version: str = "") -> bool:
    """Whether ``loadModel(name)`` (optionally of that version) succeeds in this omc."""
    import tempfile

    ver = f', {{"{version}"}}' if version else ""
    with tempfile.TemporaryDirectory() as d:
        out = run_script(omc, f"loadModel({name}{ver});\n", Path(d), timeout=120, check=False)
    return out.strip().splitlines()[:1] == ["true"]


def run_script(omc: Path, script: str, cwd: Path, timeout: float = 900, check: bool = True,
               env: Optional[Dict[str, str]] = None, name: str = "run.mos") -> str:
    """Write ``script`` to ``cwd/name``, run omc on it there, return its stdout.

    With ``check``, raise :class:`OmcError` when omc exits non-zero or times out.
    """
    cwd = Path(cwd)
    cwd.mkdir(parents=True, exist_ok=True)
    path = cwd / name
    path.write_text(script)
    try:
        p = subprocess.run([str(omc), name], cwd=cwd, env=environment(omc, env), capture_output=True, text=True,
                           timeout=timeout)
    except subprocess.TimeoutExpired as e:
        raise OmcError(f"omc {path}: no answer within {timeout:g} s; output so far:\n{e.stdout or ''}") from None
    if check and p.returncode != 0:
        raise OmcError(f"omc {path} exited with {p.returncode}:\n{p.stdout[-4000:]}\n{p.stderr[-2000:]}")
    return p.stdout


def run_mos(omc: Path, script: Path, timeout: float = 1800, env: Optional[Dict[str, str]] = None
            ) -> subprocess.CompletedProcess:
    """Run omc on an existing ``.mos`` file in the file's own folder, as its users do (``omc X.mos``).

    Returns the completed process (``stdout``, ``stderr``, ``returncode``); omc writes the
    generated code, the simulation executable and the result file into that folder.
    """
    script = Path(script).resolve()
    try:
        return subprocess.run([str(omc), script.name], cwd=script.parent, env=environment(omc, env),
                              capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired as e:
        raise OmcError(f"omc {script}: no answer within {timeout:g} s; output so far:\n{e.stdout or ''}") from None


def run_executable(exe: Path, args: Iterable[str] = (), cwd: Optional[Path] = None, timeout: float = 600,
                   env: Optional[Dict[str, str]] = None) -> subprocess.CompletedProcess:
    """Run a simulation executable that omc built, again, without compiling.

    Its flags (``-overrideFile``, ``-tolerance``, ``-r`` ...) go in ``args``.  With ``cwd``
    another folder than the executable's, ``-inputPath`` and ``-outputPath`` are added so
    that it reads its ``_init.xml`` beside itself and writes its result into ``cwd``, and
    relative paths in the model (a controller's log file) land in ``cwd`` too.
    """
    exe = Path(exe).resolve()
    cmd = [str(exe)]
    if cwd is not None and Path(cwd).resolve() != exe.parent:
        Path(cwd).mkdir(parents=True, exist_ok=True)
        cmd += [f"-inputPath={exe.parent}", f"-outputPath={Path(cwd).resolve()}"]
    cmd += list(args)
    try:
        return subprocess.run(cmd, cwd=cwd or exe.parent, env=dict(os.environ if env is None else env),
                              capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired as e:
        raise OmcError(f"{exe}: no answer within {timeout:g} s; output so far:\n{e.stdout or ''}") from None


def simulate_records(stdout: str) -> List[Dict[str, str]]:
    """The ``resultFile``, ``simulationOptions`` and ``messages`` of every ``simulate()`` record, in order."""
    records = []
    for body in re.findall(r"record SimulationResult\n(.*?)\nend SimulationResult;", stdout, flags=re.S):
        rec = {}
        for key in ("resultFile", "simulationOptions", "messages"):
            m = re.search(key + r' = "((?:[^"\\]|\\.)*)"', body, flags=re.S)
            rec[key] = m.group(1).replace('\\"', '"') if m else ""
        records.append(rec)
    return records


def simulate_messages(stdout: str) -> str:
    """The ``messages`` field of the last ``simulate()`` record in omc's output ('' if none)."""
    found = re.findall(r'messages = "((?:[^"\\]|\\.)*)"', stdout, flags=re.S)
    return found[-1] if found else ""


def result_file(stdout: str) -> str:
    """The ``resultFile`` of the last ``simulate()`` record ('' when the simulation failed)."""
    found = re.findall(r'resultFile = "([^"]*)"', stdout)
    return found[-1] if found else ""


def read_result(path: Path, names: Iterable[str]):
    """Columns ``names`` of a dsres .mat result (omc's or pyctrl-sim's), as a dict of numpy arrays."""
    from .bench.methods import read_mat

    return read_mat(path, list(names))
