# SPDX-License-Identifier: BSD-3-Clause
# Source this to work on the source tree without reinstalling after each change:
#   source tools/devenv.sh
# The Python package then comes from python/, the compiled parts from build/,
# the Modelica package from modelica/PyCtrl, and omc from build/openmodelica
# when tools/test.sh (or tools/omc.sh) has installed it there.
_pyctrl_root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
export PYTHONPATH="$_pyctrl_root/python:$_pyctrl_root/tests/fixtures${PYTHONPATH:+:$PYTHONPATH}"
export PYCTRL_LIB_DIR="$_pyctrl_root/build/csrc/lib:$_pyctrl_root/build/csrc/sim"
export PYCTRL_INCLUDE_DIR="$_pyctrl_root/csrc/include"
export PYCTRL_MODELICA_DIR="$_pyctrl_root/modelica/PyCtrl"
export PYCTRL_SIM="$_pyctrl_root/build/csrc/sim/pyctrl-sim"
if [ -x "$_pyctrl_root/build/openmodelica/bin/omc" ]; then
  export PATH="$_pyctrl_root/build/openmodelica/bin:$PATH"
  export OPENMODELICALIBRARY="$_pyctrl_root/build/openmodelica/lib/omlibrary"
fi
export PATH="$_pyctrl_root/.venv/bin:$PATH"
unset _pyctrl_root
