# SPDX-License-Identifier: BSD-3-Clause
"""FMI 2.0 Co-Simulation export of pyctrl's C plant models (benchmark method 4).

:func:`export_fmu` compiles a registered model (``pyctrl-sim --list-models``)
with the FMI glue of ``csrc/fmi`` and the CVODE integrator that pyctrl-sim
uses, and packs the result as an ``.fmu``: ``modelDescription.xml`` generated
from the model's variable table, ``binaries/<platform>/<model>`` and the
``sources/`` it was built from.  The command line is ``pyctrl fmu export``.

What the FMU does is pyctrl-sim's loop with the controller outside:
fmi2DoStep(t, h) restarts CVODE if an input changed since the last step,
then integrates to t + h without stepping past it, so stepping the FMU from
Python against a controller reproduces ``pyctrl-sim --controller ...``.

:func:`export_controller` (``pyctrl fmu export-controller``) is the other
direction: a Python controller as an FMI 2.0 or 3.0 Co-Simulation FMU over
libpyctrl (see :mod:`pyctrl.fmu._controller`).

Variables of a plant FMU: value reference = the row of the model's variable table (string
parameters follow the table); states that are also outputs appear once, as
outputs; parameters are tunable unless the model has a setup() or the name
ends in ``_start`` (those only act at initialisation).
"""
import os
import tempfile
import zipfile
from pathlib import Path

from ._build import FMUArgumentError, FMUExportError, build, check_output, platform_folder
from ._controller import ControllerFMU, export_controller

__all__ = ["export_fmu", "export_controller", "ControllerFMU", "FMUExportError", "FMUArgumentError"]


def export_fmu(model, path, *, start_time=0.0, stop_time=604800.0, step_size=900.0, tolerance=1e-6,
               keep_build=None):
    """Build the FMI 2.0 Co-Simulation FMU of a registered model.

    Parameters
    ----------
    model : str
        Model name known to pyctrl-sim, e.g. ``"room"``.
    path : str or os.PathLike
        The ``.fmu`` file to write (replaced if it exists; written through a
        temporary file, so a failed export leaves no partial FMU).
    start_time, stop_time, step_size, tolerance : float
        The DefaultExperiment written into modelDescription.xml (defaults:
        one week at 900 s, rtol 1e-6 as in pyctrl-sim).
    keep_build : str or os.PathLike, optional
        A folder (must not exist) in which to leave the build tree
        (objects, generator, unpacked FMU), for debugging.

    Returns
    -------
    pathlib.Path
        The absolute path of the FMU written.

    Raises
    ------
    FMUExportError
        If the sources, compiler, SUNDIALS or the FMI headers are missing,
        or compiling fails (the message holds the command and its output).
    """
    path = Path(path).expanduser().resolve()
    check_output(path, keep_build)  # before compiling: a bad output is known at once
    for name, value in (("start_time", start_time), ("stop_time", stop_time), ("step_size", step_size),
                        ("tolerance", tolerance)):
        if not isinstance(value, (int, float)) or value != value or value in (float("inf"), float("-inf")):
            raise FMUArgumentError(f"pyctrl fmu: {name} must be a finite number, got {value!r}")
    if not stop_time > start_time or not step_size > 0 or not tolerance > 0:
        raise FMUArgumentError(f"pyctrl fmu: need stop_time > start_time, step_size > 0 and tolerance > 0, got "
                             f"{start_time}, {stop_time}, {step_size}, {tolerance}")

    with tempfile.TemporaryDirectory(prefix="pyctrl-fmu-") as tmp:
        folder = Path(keep_build).resolve() if keep_build is not None else Path(tmp) / "build"
        result = build(model, folder, start_time=start_time, stop_time=stop_time, step_size=step_size,
                       tolerance=tolerance)
        partial = path.with_name(path.name + ".tmp")
        try:
            with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as z:
                z.write(folder / "modelDescription.xml", "modelDescription.xml")
                z.write(result.binary, f"binaries/{platform_folder()}/{result.binary.name}")
                for f in sorted(result.sources.rglob("*")):
                    if f.is_file():
                        z.write(f, "sources/" + f.relative_to(result.sources).as_posix())
            os.replace(partial, path)
        except OSError as e:
            partial.unlink(missing_ok=True)
            raise FMUExportError(f"pyctrl fmu: cannot write {path}: {e.strerror or e}") from None
    return path
