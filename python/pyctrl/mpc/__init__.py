# SPDX-License-Identifier: BSD-3-Clause
"""The central MPC of the neighbourhood (paper, "Central MPC of the neighborhood").

:mod:`.model` the aggregated one-state tank model (2), :mod:`.identify` its
parameters by Levenberg-Marquardt, :mod:`.qp` the quadratic programme (9) on
OSQP, :mod:`.predictions` the perfect predictions read from a scenario
directory.
"""
from .identify import Fit, identify, identify_from_measurements
from .model import AggregatedModel
from .predictions import Predictions, write_scenario
from .qp import CentralQP, QPResult

__all__ = ["AggregatedModel", "Fit", "identify", "identify_from_measurements", "Predictions",
           "write_scenario", "CentralQP", "QPResult"]
