# SPDX-License-Identifier: BSD-3-Clause
"""``pyctrl fmu export-controller``: a Python controller as an FMI 2.0 or 3.0 Co-Simulation FMU.

The FMU's binary is a thin C layer (``csrc/fmi/ctrl_core.c`` with
``ctrl_fmi2.c`` or ``ctrl_fmi3.c``) compiled at export time over libpyctrl,
which it opens at run time: the libpyctrl of the pyctrl installation that
exported it (its path is compiled in), or the one of ``$PYCTRL_LIB_DIR``, or
one the host process has loaded already.  libpyctrl then finds its Python
as it always does, or uses the host's interpreter when the host is Python.

The controller's module travels in ``resources/python`` unless it belongs to
an installed package (in site-packages), which must then be installed where
the FMU runs.
"""
import hashlib
import importlib.util
import json
import math
import os
import re
import shlex
import shutil
import site
import sys
import sysconfig
import tempfile
import uuid
import zipfile
from dataclasses import dataclass
from pathlib import Path
from xml.sax.saxutils import quoteattr

from .. import _paths
from ..targets import BUILTINS, parse_settings, registered, resolve
from ._build import FMUArgumentError, FMUExportError, _run, check_output, fmi_include_dir, platform_folder, source_root

#: Names of the two string parameters (value references nu+ny and nu+ny+1).
TARGET_PARAMETER = "pyctrl_target"
SETTINGS_PARAMETER = "pyctrl_settings"

_SOURCES = ("fmi/ctrl_core.c", "fmi/ctrl_core.h", "include/pyctrl.h")
_GLUE = {2: "fmi/ctrl_fmi2.c", 3: "fmi/ctrl_fmi3.c"}
_HEADER = {2: "fmi2Functions.h", 3: "fmi3Functions.h"}
_CFLAGS = ["-std=c99", "-O2", "-fPIC", "-fvisibility=hidden", "-Wall", "-Wextra"]
_MAX_SIZE = 100000
_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_.\[\],]*$")


@dataclass
class ControllerFMU:
    """What :func:`export_controller` wrote."""

    path: Path
    fmi_version: int
    guid: str
    can_get_and_set_state: bool
    state_reason: str  # why not, when it cannot
    carried: list      # files of the controller's module in resources/python


def _names(given, n, prefix, what):
    if given is None:
        return [f"{prefix}{i + 1}" for i in range(n)]
    names = [s.strip() for s in given] if not isinstance(given, str) else [s.strip() for s in given.split(",")]
    if len(names) != n:
        raise FMUArgumentError(f"pyctrl fmu: --{what} names {len(names)} variables ({', '.join(names)}) but "
                             f"--{'nu' if what == 'inputs' else 'ny'} is {n}")
    for name in names:
        if not _NAME.match(name):
            raise FMUArgumentError(f"pyctrl fmu: --{what}: {name!r} is not a variable name (letters, digits, '_', "
                                 f"'.', starting with a letter or '_')")
    return names


def _check_request(target, nu, ny, settings, inputs, outputs, sample_period, fmi_version):
    if not isinstance(target, str) or not target.strip():
        raise FMUArgumentError("pyctrl fmu: the controller target is empty; give 'package.module:Name' or a "
                             f"registered name ({', '.join(sorted(BUILTINS))})")
    for name, n in (("nu", nu), ("ny", ny)):
        if not isinstance(n, int) or isinstance(n, bool) or not 0 <= n <= _MAX_SIZE:
            raise FMUArgumentError(f"pyctrl fmu: --{name} must be a whole number from 0 to {_MAX_SIZE}, got {n!r}")
    if fmi_version not in (2, 3):
        raise FMUArgumentError(f"pyctrl fmu: --fmi must be 2 or 3, got {fmi_version!r}")
    if sample_period is not None and (not isinstance(sample_period, (int, float)) or not math.isfinite(sample_period)
                                      or sample_period <= 0):
        raise FMUArgumentError(f"pyctrl fmu: --sample-period must be a finite number of seconds > 0, got "
                             f"{sample_period!r}")
    try:
        parsed = parse_settings(settings)
    except Exception as e:
        raise FMUArgumentError(f"pyctrl fmu: --settings: {e}") from None
    ins = _names(inputs, nu, "u", "inputs")
    outs = _names(outputs, ny, "y", "outputs")
    seen = {}
    # "time": FMI 3's independent variable (kept free in both versions, so one set of names fits both).
    for name in ins + outs + [TARGET_PARAMETER, SETTINGS_PARAMETER, "time"]:
        if name in seen:
            raise FMUArgumentError(f"pyctrl fmu: the variable name {name!r} is used twice (inputs, outputs, "
                                 f"{TARGET_PARAMETER}, {SETTINGS_PARAMETER} and time must all differ)")
        seen[name] = True
    return parsed, ins, outs


def _probe(target, settings, nu, ny):
    """Create the controller once, here: a wrong target or settings is known at export, and whether
    its state can be saved decides canGetAndSetFMUstate."""
    from .._embed import format_exception
    from ..targets import load
    from ._state import check

    try:
        loaded = load(target, settings, nu, ny)
    except (Exception, KeyboardInterrupt, SystemExit) as e:
        # A constructor that raises KeyboardInterrupt or SystemExit is a controller that cannot be
        # made, like any other exception (the FMU reports it the same way): one line, no traceback.
        from ..errors import SettingsError

        text = format_exception(e).strip().splitlines()
        # Settings the controller refuses are a bad argument (exit 2), as in pyctrl-sim; any other
        # failure to make it is the controller's (exit 1).  A keyword the constructor does not take
        # is refused settings too: pyctrl-sim (csrc/sim/run.c, is_settings_error) and pyctrl simulate
        # say 2 for exactly this TypeError text, and the neighbourhood commands check the names
        # against the signature; any other TypeError stays the controller's own failure.
        refused = isinstance(e, SettingsError) or (
            isinstance(e, TypeError) and "got an unexpected keyword argument" in str(e))
        error = FMUArgumentError if refused else FMUExportError
        raise error(f"pyctrl fmu: cannot create controller {target!r} (nu={nu}, ny={ny}): "
                             f"{text[-1] if text else type(e).__name__}") from None
    try:
        reason = check(loaded.exchange)
    finally:
        if loaded.close is not None:
            try:
                loaded.close()
            except (Exception, KeyboardInterrupt, SystemExit):  # the probe's close() says nothing about the FMU
                pass
    return reason


def _installed_roots():
    roots = [Path(p).resolve() for p in site.getsitepackages() + [site.getusersitepackages()]]
    roots += [Path(sysconfig.get_paths()[k]).resolve() for k in ("purelib", "platlib", "stdlib")]
    roots.append(_paths.PACKAGE_DIR)
    return roots


def _module_to_carry(target):
    """The file or package folder of the target's module when it is not installed, else None."""
    text = target.strip()
    if ":" not in text:
        text = registered().get(text, text)
    module = text.partition(":")[0]
    top = module.split(".")[0]
    spec = importlib.util.find_spec(top)
    if spec is None or not spec.origin or spec.origin in ("built-in", "frozen"):
        return None
    origin = Path(spec.origin).resolve()
    where = origin.parent if spec.submodule_search_locations else origin
    for root in _installed_roots():
        if where == root or root in where.parents:
            return None
    return where


def _c_string(text):
    """A C string literal for any text (octal escapes: no trigraph, no \\u, no line break)."""
    out = []
    for b in text.encode("utf-8"):
        c = chr(b)
        out.append(c if (c.isalnum() and b < 128) or c in " _-:.,/{}[]=+" else f"\\{b:03o}")
    return '"' + "".join(out) + '"'


def _platform(fmi_version):
    """binaries/ subfolder: FMI 2 "linux64"; FMI 3 the "<arch>-<os>" tuple."""
    if fmi_version == 2:
        return platform_folder()
    import platform
    arch = {"amd64": "x86_64", "arm64": "aarch64"}.get(platform.machine().lower(), platform.machine().lower())
    system = {"win32": "windows"}.get(sys.platform, "darwin" if sys.platform == "darwin" else "linux")
    return f"{arch}-{system}"


def _model_identifier(path):
    ident = re.sub(r"[^A-Za-z0-9_]", "_", path.stem)
    return ident if ident and not ident[0].isdigit() else "_" + ident


def _xml(fmi_version, *, identifier, guid, target, settings_text, ins, outs, sample_period, can_state, version):
    q = quoteattr
    desc = f"Python controller {target} through libpyctrl"
    state = "true" if can_state else "false"
    step = f' stepSize="{sample_period!r}"' if sample_period else ""
    lines = ['<?xml version="1.0" encoding="UTF-8"?>']
    n_in, n_out = len(ins), len(outs)
    if fmi_version == 2:
        lines += [
            f'<fmiModelDescription fmiVersion="2.0" modelName={q(identifier)} guid="{guid}" description={q(desc)}'
            f' generationTool="pyctrl {version}" variableNamingConvention="flat" numberOfEventIndicators="0">',
            f'  <CoSimulation modelIdentifier={q(identifier)} canHandleVariableCommunicationStepSize="true"'
            f' canGetAndSetFMUstate="{state}" canSerializeFMUstate="{state}"'
            f' canNotUseMemoryManagementFunctions="true"/>',
            '  <LogCategories>',
            '    <Category name="logStatusError" description="errors: the Python traceback, target and time"/>',
            '    <Category name="logAll" description="everything else"/>',
            '  </LogCategories>',
            f'  <DefaultExperiment startTime="0.0"{step}/>',
            '  <ModelVariables>']
        for i, name in enumerate(ins):
            lines.append(f'    <ScalarVariable name={q(name)} valueReference="{i}" causality="input" '
                         f'variability="continuous"><Real start="0.0"/></ScalarVariable>')
        for i, name in enumerate(outs):
            lines.append(f'    <ScalarVariable name={q(name)} valueReference="{n_in + i}" causality="output" '
                         f'variability="discrete"><Real/></ScalarVariable>')
        for i, (name, value) in enumerate(((TARGET_PARAMETER, target), (SETTINGS_PARAMETER, settings_text))):
            lines.append(f'    <ScalarVariable name={q(name)} valueReference="{n_in + n_out + i}" '
                         f'causality="parameter" variability="fixed" initial="exact"><String start={q(value)}/>'
                         f'</ScalarVariable>')
        lines += ['  </ModelVariables>', '  <ModelStructure>']
        if outs:
            lines.append('    <Outputs>')
            lines += [f'      <Unknown index="{n_in + i + 1}"/>' for i in range(n_out)]
            lines += ['    </Outputs>', '    <InitialUnknowns>']
            lines += [f'      <Unknown index="{n_in + i + 1}" dependencies=""/>' for i in range(n_out)]
            lines.append('    </InitialUnknowns>')
        lines += ['  </ModelStructure>', '</fmiModelDescription>', '']
        return "\n".join(lines)
    lines += [
        f'<fmiModelDescription fmiVersion="3.0" modelName={q(identifier)} instantiationToken="{guid}"'
        f' description={q(desc)} generationTool="pyctrl {version}" variableNamingConvention="flat">',
        f'  <CoSimulation modelIdentifier={q(identifier)} canHandleVariableCommunicationStepSize="true"'
        f' canGetAndSetFMUState="{state}" canSerializeFMUState="{state}" hasEventMode="false"'
        f' providesIntermediateUpdate="false"/>',
        '  <LogCategories>',
        '    <Category name="logStatusError" description="errors: the Python traceback, target and time"/>',
        '    <Category name="logAll" description="everything else"/>',
        '  </LogCategories>',
        f'  <DefaultExperiment startTime="0.0"{step}/>',
        '  <ModelVariables>']
    for i, name in enumerate(ins):
        lines.append(f'    <Float64 name={q(name)} valueReference="{i}" causality="input" variability="continuous"'
                     f' start="0.0"/>')
    for i, name in enumerate(outs):
        lines.append(f'    <Float64 name={q(name)} valueReference="{n_in + i}" causality="output"'
                     f' variability="discrete"/>')
    for i, (name, value) in enumerate(((TARGET_PARAMETER, target), (SETTINGS_PARAMETER, settings_text))):
        lines.append(f'    <String name={q(name)} valueReference="{n_in + n_out + i}" causality="parameter"'
                     f' variability="fixed"><Start value={q(value)}/></String>')
    lines.append(f'    <Float64 name="time" valueReference="{n_in + n_out + 2}" causality="independent"'
                 f' variability="continuous"/>')
    lines += ['  </ModelVariables>', '  <ModelStructure>']
    lines += [f'    <Output valueReference="{n_in + i}"/>' for i in range(n_out)]
    lines += [f'    <InitialUnknown valueReference="{n_in + i}" dependencies=""/>' for i in range(n_out)]
    lines += ['  </ModelStructure>', '</fmiModelDescription>', '']
    return "\n".join(lines)


def export_controller(target, path, *, nu, ny, settings=None, inputs=None, outputs=None, sample_period=None,
                      fmi_version=2, keep_build=None):
    """Write a Co-Simulation FMU (FMI 2.0, or 3.0 with ``fmi_version=3``) around a Python controller.

    Parameters
    ----------
    target : str
        ``"package.module:Name"`` or a registered name, as for libpyctrl.
    path : str or os.PathLike
        The ``.fmu`` to write (through a temporary file: a failed export leaves none).
    nu, ny : int
        Number of inputs and outputs (Real / Float64 variables).
    settings : str, optional
        JSON object text: the default of the string parameter ``pyctrl_settings``.
    inputs, outputs : list of str or comma-separated str, optional
        Variable names (default ``u1..``, ``y1..``).
    sample_period : float, optional
        Call exchange at ``start + k * sample_period`` inside each step, holding the
        outputs between; default: once per doStep, at its communication point.
    fmi_version : 2 or 3
    keep_build : path, optional
        A folder (must not exist) in which to leave the build tree.

    Returns
    -------
    ControllerFMU
    """
    from .. import __version__

    path = Path(path).expanduser().resolve()
    check_output(path, keep_build)
    parsed, ins, outs = _check_request(target, nu, ny, settings, inputs, outputs, sample_period, fmi_version)
    settings_text = settings.strip() if isinstance(settings, str) else ""
    target = target.strip()
    reason = _probe(target, parsed, nu, ny)
    can_state = reason is None
    carry = _module_to_carry(target)
    try:
        libpyctrl = str(_paths.libpyctrl_path())
    except FileNotFoundError as e:
        raise FMUExportError(f"pyctrl fmu: {e}") from None
    root = source_root()
    missing = [r for r in _SOURCES + (_GLUE[fmi_version],) if not (root / r).is_file()]
    if missing:
        raise FMUExportError(f"pyctrl fmu: the controller FMU sources {', '.join(missing)} are not in {root}; "
                             "reinstall pyctrl or set PYCTRL_CSRC_DIR")
    fmi_inc = fmi_include_dir()
    if not (fmi_inc / _HEADER[fmi_version]).is_file():
        raise FMUExportError(f"pyctrl fmu: {_HEADER[fmi_version]} is not in {fmi_inc}; upgrade fmpy or set "
                             "PYCTRL_FMI_INCLUDE_DIR to a folder with the FMI headers")
    cc = shlex.split(os.environ.get("CC", "cc"))
    identifier = _model_identifier(path)

    with tempfile.TemporaryDirectory(prefix="pyctrl-fmu-") as tmp:
        folder = Path(keep_build).expanduser().resolve() if keep_build is not None else Path(tmp) / "build"
        sources = folder / "sources"
        resources = folder / "resources"
        sources.mkdir(parents=True)
        resources.mkdir()
        for rel in _SOURCES + (_GLUE[fmi_version],):
            shutil.copy2(root / rel, sources / Path(rel).name)
        carried = []
        if carry is not None:
            dest = resources / "python" / carry.name
            if carry.is_dir():
                shutil.copytree(carry, dest, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
            else:
                dest.parent.mkdir()
                shutil.copy2(carry, dest)
            carried = sorted(p.relative_to(resources).as_posix() for p in resources.rglob("*") if p.is_file())

        # The GUID: the description (with a placeholder) and every byte shipped.
        draft = _xml(fmi_version, identifier=identifier, guid="@GUID@", target=target, settings_text=settings_text,
                     ins=ins, outs=outs, sample_period=sample_period, can_state=can_state, version=__version__)
        digest = hashlib.sha256(draft.encode() + repr((sample_period, libpyctrl)).encode())
        for f in sorted(p for p in folder.rglob("*") if p.is_file()):
            digest.update(f.relative_to(folder).as_posix().encode() + b"\0" + f.read_bytes() + b"\0")
        guid = "{" + str(uuid.UUID(bytes=digest.digest()[:16], version=5)) + "}"
        xml = draft.replace("@GUID@", guid)
        (folder / "modelDescription.xml").write_text(xml)
        (sources / "ctrl_config.h").write_text(
            "/* ctrl_config.h - written by pyctrl fmu export-controller.\n"
            " * SPDX-License-Identifier: BSD-3-Clause */\n"
            f"#define CTRL_GUID {_c_string(guid)}\n"
            f"#define CTRL_NU {nu}\n#define CTRL_NY {ny}\n"
            f"#define CTRL_TARGET {_c_string(target)}\n"
            f"#define CTRL_SETTINGS {_c_string(settings_text)}\n"
            f"#define CTRL_SAMPLE_PERIOD {float(sample_period or 0.0)!r}\n"
            f"#define CTRL_LIBPYCTRL {_c_string(libpyctrl)}\n"
            f"#define CTRL_CARRIES_MODULE {1 if carried else 0}\n"
            f"#define CTRL_CAN_STATE {1 if can_state else 0}\n")

        commands = []
        objects = []
        for rel in ("ctrl_core.c", Path(_GLUE[fmi_version]).name):
            obj = folder / (Path(rel).stem + ".o")
            _run([*cc, *_CFLAGS, f"-I{sources}", f"-I{fmi_inc}", "-c", str(sources / rel), "-o", str(obj)],
                 commands, f"compiling {rel}")
            objects.append(str(obj))
        bin_dir = folder / "binaries" / _platform(fmi_version)
        bin_dir.mkdir(parents=True)
        binary = bin_dir / (identifier + (".dylib" if sys.platform == "darwin" else ".so"))
        no_undefined = ["-Wl,--no-undefined"] if sys.platform.startswith("linux") else []
        _run([*cc, "-shared", "-o", str(binary), *objects, "-ldl", "-lpthread", "-lm", *no_undefined], commands,
             f"linking {binary.name}")

        partial = path.with_name(path.name + ".tmp")
        try:
            with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as z:
                z.write(folder / "modelDescription.xml", "modelDescription.xml")
                z.write(binary, f"binaries/{_platform(fmi_version)}/{binary.name}")
                for sub in ("sources", "resources"):
                    for f in sorted((folder / sub).rglob("*")):
                        if f.is_file():
                            z.write(f, f"{sub}/" + f.relative_to(folder / sub).as_posix())
            os.replace(partial, path)
        except OSError as e:
            partial.unlink(missing_ok=True)
            raise FMUExportError(f"pyctrl fmu: cannot write {path}: {e.strerror or e}") from None
    return ControllerFMU(path, fmi_version, guid, can_state, reason or "", carried)
