# SPDX-License-Identifier: BSD-3-Clause
"""The aggregated tank model of the MPC, the paper's equation (2):

    theta[i+1] = theta[i] + a (theta[i] - theta_out[i]) + c u[i]

theta   degC  mean of the 33 tank temperatures (theta[0] from the measurements, eq. (3))
theta_out degC outdoor temperature over step i
u       W     total electric power of the heat pumps charging tanks over step i
a       1     loss per step (negative), c  K/W  heating per step and watt

A step is the MPC period, 900 s.  The defaults are computed, not identified:
a 0.3 m3 tank holds 1.25 MJ/K and loses UA = 1.6 W/K, so a = -1.6 * 900 /
1.25e6; a heat pump charging at COP 2.2 heats the mean of 33 tanks by
c = 2.2 * 900 / (33 * 1.25e6) K per W and step.  Identify them on simulation
data (:func:`pyctrl.mpc.identify`) for real use.
"""
from dataclasses import dataclass

import numpy as np

DEFAULT_A = -1.6 * 900.0 / 1.254e6
DEFAULT_C = 2.2 * 900.0 / (33 * 1.254e6)


@dataclass(frozen=True)
class AggregatedModel:
    """Parameters ``a`` (1 per step) and ``c`` (K per W and step) of equation (2)."""

    a: float = DEFAULT_A
    c: float = DEFAULT_C

    def simulate(self, theta0, theta_out, u):
        """theta[0..N] from theta0 and the N values of theta_out and u."""
        theta_out = np.asarray(theta_out, float)
        u = np.asarray(u, float)
        theta = np.empty(len(u) + 1)
        theta[0] = theta0
        for i in range(len(u)):
            theta[i + 1] = theta[i] + self.a * (theta[i] - theta_out[i]) + self.c * u[i]
        return theta
