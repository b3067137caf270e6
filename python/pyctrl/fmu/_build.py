# SPDX-License-Identifier: BSD-3-Clause
"""Compiling a model into an FMI 2.0 Co-Simulation FMU with the system C compiler.

Why at export time rather than prebuilt by CMake: the FMU then carries the
exact sources its binary was built from (``sources/``), the GUID can be
derived from those sources, and pip-installing pyctrl needs neither fmpy
nor one binary per model.  What is needed at export time: a C99 compiler
(``$CC`` or ``cc``), the SUNDIALS headers and libraries (Debian
``libsundials-dev``; static archives are preferred so the FMU runs where
SUNDIALS is not installed) and the FMI 2.0 headers that fmpy ships.

Where things are looked for, in order:

sources     ``$PYCTRL_CSRC_DIR``, ``<package>/csrc`` (a wheel), ``<repo>/csrc``
            (a source checkout)
SUNDIALS    ``$PYCTRL_SUNDIALS_INCLUDE_DIR`` / ``$PYCTRL_SUNDIALS_LIB_DIR``,
            then ``fmu_build.json`` next to libpyctrl_sim (what CMake found
            when pyctrl was built), then the usual system folders
FMI headers ``$PYCTRL_FMI_INCLUDE_DIR``, then ``fmpy/c-code``
"""
import hashlib
import json
import os
import re
import shlex
import shutil
import subprocess
import sys
import tempfile
import uuid
from dataclasses import dataclass, field
from pathlib import Path
from typing import List

from .. import _paths
from ..errors import PyctrlError

#: The SUNDIALS libraries the integrator uses, in link order.
SUNDIALS_LIBS = ("sundials_cvode", "sundials_sunlinsoldense", "sundials_sunlinsolband",
                 "sundials_sunmatrixdense", "sundials_sunmatrixband", "sundials_nvecserial")

#: Project headers copied flat into sources/ (the FMU's sources compile with -I sources).
_HEADERS = ("include/pyctrl_model.h", "sim/integrator.h", "sim/blocks.h", "sim/ranges.h", "fmi/fmu_rules.h")
#: Sources of the FMU binary besides the models, flat in sources/.
_GLUE = ("fmi/fmi2_cs.c", "sim/integrator.c", "sim/blocks.c", "sim/ranges.c")
_DESCRIBER = "fmi/model_description.c"

_CFLAGS = ["-std=c99", "-O2", "-fPIC", "-fvisibility=hidden", "-Wall", "-Wextra"]


class FMUExportError(PyctrlError, RuntimeError):
    """An FMU could not be built: a missing compiler, header or library, or a compiler error."""


class FMUArgumentError(FMUExportError):
    """A bad argument of an export (model, output path, sizes, names, settings): exit 2 on the command line."""


def platform_folder():
    """The FMI 2.0 binaries/ subfolder for this machine."""
    bits = "64" if sys.maxsize > 2 ** 32 else "32"
    if sys.platform.startswith("linux"):
        return "linux" + bits
    if sys.platform == "darwin":
        return "darwin" + bits
    if sys.platform == "win32":
        return "win" + bits
    raise FMUExportError(f"pyctrl fmu: no FMI 2.0 platform name for {sys.platform!r}")


def _shared_suffix():
    return {"darwin": ".dylib", "win32": ".dll"}.get(sys.platform, ".so")


# ------------------------------------------------------------------ locating

def source_root():
    """The folder holding include/, sim/, fmi/ and models/ (the C sources of pyctrl)."""
    candidates = []
    env = os.environ.get("PYCTRL_CSRC_DIR", "").strip()
    if env:
        candidates.append(Path(env).expanduser().resolve())
    candidates += [_paths.PACKAGE_DIR / "csrc", _paths.PACKAGE_DIR.parents[1] / "csrc"]
    for c in candidates:
        if all((c / f).is_file() for f in _HEADERS + _GLUE + ("models/registry.c",)):
            return c
    where = ", ".join(str(c) for c in candidates)
    raise FMUExportError(f"pyctrl fmu: the C sources (fmi/fmi2_cs.c, sim/integrator.c, models/...) are not in "
                         f"{where}; reinstall pyctrl (pip install .) or set PYCTRL_CSRC_DIR to the csrc folder "
                         f"of a pyctrl checkout")


def fmi_include_dir():
    """The folder with fmi2Functions.h (fmpy's copy of the FMI 2.0 headers)."""
    env = os.environ.get("PYCTRL_FMI_INCLUDE_DIR", "").strip()
    if env:
        d = Path(env).expanduser().resolve()
        if (d / "fmi2Functions.h").is_file():
            return d
        raise FMUExportError(f"pyctrl fmu: PYCTRL_FMI_INCLUDE_DIR={env} holds no fmi2Functions.h")
    try:
        import fmpy
    except ImportError:
        from .. import _optional

        raise FMUExportError(_optional.message("fmpy", "pyctrl fmu (its FMI headers)") +
                             "; or set PYCTRL_FMI_INCLUDE_DIR to a folder with the FMI headers") from None
    d = Path(fmpy.__file__).resolve().parent / "c-code"
    if not (d / "fmi2Functions.h").is_file():
        raise FMUExportError(f"pyctrl fmu: fmpy {fmpy.__version__} has no FMI 2.0 headers in {d}")
    return d


def _recorded_sundials():
    """What CMake found when pyctrl was built (fmu_build.json next to libpyctrl_sim), or {}."""
    for d in _paths.lib_dirs():
        f = d / "fmu_build.json"
        if f.is_file():
            try:
                return json.loads(f.read_text())
            except (OSError, ValueError):
                return {}
    return {}


def _multiarch_dirs(cc):
    try:
        out = subprocess.run([*cc, "-print-multiarch"], capture_output=True, text=True, timeout=30).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        out = ""
    return [Path("/usr/lib") / out, Path("/usr/local/lib") / out] if out else []


@dataclass
class Sundials:
    include_dir: Path
    link_args: List[str]
    static: bool


def find_sundials(cc):
    """SUNDIALS headers and the link arguments for CVODE (static archives if all exist)."""
    recorded = _recorded_sundials()
    inc_env = os.environ.get("PYCTRL_SUNDIALS_INCLUDE_DIR", "").strip()
    lib_env = os.environ.get("PYCTRL_SUNDIALS_LIB_DIR", "").strip()
    inc_candidates = [Path(p) for p in (inc_env, recorded.get("include_dir", "")) if p]
    inc_candidates += [Path("/usr/include"), Path("/usr/local/include"), Path("/opt/homebrew/include")]
    lib_candidates = [Path(p) for p in (lib_env, recorded.get("lib_dir", "")) if p]
    lib_candidates += _multiarch_dirs(cc) + [Path("/usr/lib64"), Path("/usr/lib"), Path("/usr/local/lib"),
                                             Path("/opt/homebrew/lib")]
    include = next((d for d in inc_candidates if (d / "cvode" / "cvode.h").is_file()), None)
    if include is None:
        raise FMUExportError("pyctrl fmu: SUNDIALS headers (cvode/cvode.h) not found in "
                             + ", ".join(map(str, inc_candidates))
                             + "; install SUNDIALS (Debian: apt install libsundials-dev) or set "
                               "PYCTRL_SUNDIALS_INCLUDE_DIR")
    for d in lib_candidates:
        archives = [d / f"lib{name}.a" for name in SUNDIALS_LIBS]
        if all(a.is_file() for a in archives):
            # Static: the FMU runs without SUNDIALS installed, and its
            # symbols stay private (--exclude-libs), so an importer that
            # loads another SUNDIALS cannot clash with it.
            exclude = ["-Wl,--exclude-libs,ALL"] if sys.platform.startswith("linux") else []
            return Sundials(include, exclude + [str(a) for a in archives], True)
    for d in lib_candidates:
        if (d / f"libsundials_cvode{_shared_suffix()}").is_file():
            return Sundials(include, [f"-L{d}", f"-Wl,-rpath,{d}"] + [f"-l{n}" for n in SUNDIALS_LIBS], False)
    raise FMUExportError("pyctrl fmu: SUNDIALS libraries (libsundials_cvode) not found in "
                         + ", ".join(map(str, lib_candidates))
                         + "; install SUNDIALS (Debian: apt install libsundials-dev) or set PYCTRL_SUNDIALS_LIB_DIR")


# ------------------------------------------------------------------ checking a request

def registered_models(root):
    """The model names of the registry in ``root/models/registry.c``, in its order, or None.

    Read from the sources the FMU is built from (not from libpyctrl_sim, which may be older
    or absent), so that a wrong name is refused before anything is compiled.  None when the
    sources are not laid out as expected: the generator, which knows the registry for sure,
    then refuses a wrong name after compiling.
    """
    try:
        registry = (root / "models" / "registry.c").read_text()
        table = re.search(r"registry\[\]\s*=\s*\{(.*?)\};", registry, re.S)
        symbols = re.findall(r"&\s*(pyctrl_model_\w+)", table.group(1)) if table else []
        texts = [p.read_text() for p in sorted((root / "models").rglob("*.c"))]
    except (OSError, UnicodeDecodeError):
        return None
    names = []
    for sym in symbols:
        pattern = re.compile(r"const\s+pyctrl_model\s+" + sym + r'\s*=\s*\{\s*"([^"]+)"')
        found = next((m.group(1) for t in texts for m in [pattern.search(t)] if m), None)
        if found is None:
            return None
        names.append(found)
    return names or None


def check_model(model, root=None):
    """Refuse an unknown model name before compiling (see :func:`registered_models`)."""
    names = registered_models(root if root is not None else source_root())
    if names is not None and model not in names:
        raise FMUArgumentError(f"pyctrl fmu: unknown model \"{model}\" (known: {', '.join(names)}; see "
                             f"pyctrl-sim --list-models)")


def check_output(path, keep_build=None):
    """Refuse an output that cannot be written, before compiling; one line naming what is wrong.

    ``path`` is the ``.fmu`` file (its folder must be a writable folder; the file itself, if it
    exists, a file), ``keep_build`` the optional folder to leave the build tree in (must not
    exist; its parent must be a writable folder).
    """
    path = Path(path)
    if path.suffix != ".fmu":
        raise FMUArgumentError(f"pyctrl fmu: the output file must end in .fmu, got {path.name!r}")
    if path.is_dir():
        raise FMUArgumentError(f"pyctrl fmu: the output {path} is a folder; give a file name ending in .fmu")
    _writable_folder(path.parent, f"the folder of {path}")
    if keep_build is not None:
        keep = Path(keep_build).expanduser().resolve()
        if keep.exists() or keep.is_symlink():
            raise FMUArgumentError(f"pyctrl fmu: --keep-build {keep} exists; give a folder that does not exist yet")
        _writable_folder(keep.parent, f"the folder of --keep-build {keep}")


def _writable_folder(folder, what):
    # Each part up the tree: "is a file" names the part that is one.
    for part in [folder, *folder.parents]:
        if part.exists():
            if not part.is_dir():
                raise FMUArgumentError(f"pyctrl fmu: {what} cannot be made: {part} is a file, not a folder")
            break
    if not folder.is_dir():
        raise FMUArgumentError(f"pyctrl fmu: {what} does not exist; create it first")
    # Trying is the only sure test (root ignores permission bits, a read-only mount does not).
    try:
        fd, probe = tempfile.mkstemp(dir=folder, prefix=".pyctrl-fmu-", suffix=".probe")
        os.close(fd)
        os.unlink(probe)
    except OSError as e:
        raise FMUArgumentError(f"pyctrl fmu: {what} is not writable: {e.strerror or e}") from None


# ------------------------------------------------------------------ building

@dataclass
class BuildResult:
    """What :func:`build` made in its folder."""

    model: str
    model_description: str
    guid: str
    binary: Path
    sources: Path
    static_sundials: bool
    commands: List[List[str]] = field(default_factory=list)


def _run(cmd, commands, what):
    commands.append(cmd)
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    except FileNotFoundError:
        raise FMUExportError(f"pyctrl fmu: cannot run the C compiler {cmd[0]!r}; install one or set CC") from None
    if proc.returncode != 0:
        raise FMUExportError(f"pyctrl fmu: {what} failed (exit {proc.returncode}):\n  {shlex.join(cmd)}\n"
                             f"{proc.stderr.strip() or proc.stdout.strip()}")
    return proc.stdout


def _model_sources(root):
    """The .c files of the model object library, relative to models/.

    The add_library(pyctrl_models ...) list of models/CMakeLists.txt (the
    live truth in a checkout; installed with the sources in a wheel), else
    what CMake compiled into libpyctrl_sim (fmu_build.json), else every .c
    file: model files being written but not yet built are left out.
    """
    cmake = root / "models" / "CMakeLists.txt"
    if cmake.is_file():
        text = cmake.read_text()
        start = text.find("add_library(pyctrl_models")
        if start >= 0:
            block = text[start:text.index(")", start)]
            files = [w for w in block.split() if w.endswith(".c")]
            if files and all((root / "models" / f).is_file() for f in files):
                return files
    recorded = _recorded_sundials().get("model_sources")
    if recorded and all((root / "models" / f).is_file() for f in recorded):
        return list(recorded)
    return sorted(p.relative_to(root / "models").as_posix() for p in (root / "models").rglob("*.c"))


def _stage_sources(root, sources):
    """Copy what the FMU is built from into sources/ (project headers flat, models as a tree)."""
    for rel in _HEADERS + _GLUE:
        shutil.copy2(root / rel, sources / Path(rel).name)
    model_files = []
    for f in sorted((root / "models").rglob("*.h")):
        target = sources / "models" / f.relative_to(root / "models")
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(f, target)
    for rel in _model_sources(root):
        target = sources / "models" / rel
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(root / "models" / rel, target)
        model_files.append(target.relative_to(sources).as_posix())
    return [Path(g).name for g in _GLUE] + model_files


def build(model, folder, *, start_time=0.0, stop_time=604800.0, step_size=900.0, tolerance=1e-6):
    """Build the FMU parts of model in folder (modelDescription.xml, binaries/, sources/).

    Returns a :class:`BuildResult`; raises :class:`FMUExportError` naming the step that failed.
    """
    from .. import __version__

    cc = shlex.split(os.environ.get("CC", "cc"))
    root = source_root()
    check_model(model, root)
    fmi_inc = fmi_include_dir()
    sundials = find_sundials(cc)
    folder = Path(folder)
    sources = folder / "sources"
    objects = folder / "obj"
    sources.mkdir(parents=True)
    objects.mkdir()
    commands = []

    c_files = _stage_sources(root, sources)
    cflags = _CFLAGS + [f"-I{sources}", f"-I{sources / 'models'}", f"-I{sundials.include_dir}", f"-I{fmi_inc}"]

    # 1. The model sources, once, for both the describer and the FMU.
    model_objects = []
    for i, rel in enumerate(c for c in c_files if c.startswith("models/")):
        obj = objects / f"m{i}.o"
        _run([*cc, *cflags, "-c", str(sources / rel), "-o", str(obj)], commands, f"compiling {rel}")
        model_objects.append(str(obj))

    # 2. modelDescription.xml from the variable table, then the GUID from it
    #    and every source byte: the same sources give the same GUID.
    describer = folder / ("describe.exe" if sys.platform == "win32" else "describe")
    _run([*cc, *cflags, str(root / _DESCRIBER), *model_objects, "-lm", "-o", str(describer)], commands,
         "building the modelDescription.xml generator")
    xml = _run([str(describer), model, __version__, repr(float(start_time)), repr(float(stop_time)),
                repr(float(step_size)), repr(float(tolerance)), *c_files], commands,
               f"describing model {model}")
    digest = hashlib.sha256(xml.encode())
    for rel in sorted(p.relative_to(sources).as_posix() for p in sources.rglob("*") if p.is_file()):
        digest.update(rel.encode() + b"\0" + (sources / rel).read_bytes() + b"\0")
    guid = "{" + str(uuid.UUID(bytes=digest.digest()[:16], version=5)) + "}"
    xml = xml.replace("@GUID@", guid)
    (folder / "modelDescription.xml").write_text(xml)
    (sources / "fmu_config.h").write_text(
        "/* fmu_config.h - written by pyctrl fmu export: the model this FMU holds and its GUID.\n"
        " * SPDX-License-Identifier: BSD-3-Clause */\n"
        f"#define PYCTRL_FMU_MODEL {json.dumps(model)}\n"
        f"#define PYCTRL_FMU_GUID {json.dumps(guid)}\n")

    # 3. The glue and the integrator, then the shared library.
    glue_objects = []
    for i, rel in enumerate(c for c in c_files if not c.startswith("models/")):
        obj = objects / f"g{i}.o"
        _run([*cc, *cflags, "-c", str(sources / rel), "-o", str(obj)], commands, f"compiling {rel}")
        glue_objects.append(str(obj))
    bin_dir = folder / "binaries" / platform_folder()
    bin_dir.mkdir(parents=True)
    binary = bin_dir / (model + _shared_suffix())
    no_undefined = ["-Wl,--no-undefined"] if sys.platform.startswith("linux") else []
    _run([*cc, "-shared", "-o", str(binary), *glue_objects, *model_objects, *sundials.link_args, "-lm",
          *no_undefined], commands, f"linking {binary.name}")
    return BuildResult(model, xml, guid, binary, sources, sundials.static, commands)
