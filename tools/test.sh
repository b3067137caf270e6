#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# Runs every test of pyctrl: installs and builds (tools/setup.sh), then ctest and pytest.
# Extra arguments go to pytest (e.g. tools/test.sh -k simulate).
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/setup.sh"
cd "$PYCTRL_ROOT/build"
say "ctest"
ctest --output-on-failure
cd "$PYCTRL_ROOT"
say "pytest"
"$VENV/bin/python" -m pytest tests "$@"
