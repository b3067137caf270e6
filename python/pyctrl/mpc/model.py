# SPDX-License-Identifier: BSD-3-Clause
"""The aggregated tank model of the MPC, the paper's equation (2):

    theta[i+1] = theta[i] + a (theta[i] - theta_out[i]) + c u[i]  [+ e d[i]]

theta   degC  mean of the 33 tank temperatures (theta[0] from the measurements, eq. (3))
theta_out degC outdoor temperature over step i
u       W     total electric power of the heat pumps charging tanks over step i
a       1     loss per step (negative), c  K/W  heating per step and watt
d       W     (not in the paper; the labelled variant of MarketMPC, ``draws=True``)
              the predicted heat of the DHW draws over step i, e K/W per step
              (negative); e = 0 is the paper's model

A step is the MPC period, 900 s.  The defaults are computed, not identified:
a 0.3 m3 tank holds 1.25 MJ/K and loses UA = 1.6 W/K, so a = -1.6 * 900 /
1.25e6; a heat pump charging at COP 2.2 heats the mean of 33 tanks by
c = 2.2 * 900 / (33 * 1.25e6) K per W and step.  They are a fallback only:
identify them on a training run of the plant
(:func:`pyctrl.neighborhood.identification.identify_plant`, which calls
:func:`pyctrl.mpc.identify`); fitted on the mean of the top sensors, c is
several times smaller (the coil heats the lower layers first).
"""
from dataclasses import dataclass

import numpy as np

DEFAULT_A = -1.6 * 900.0 / 1.254e6
DEFAULT_C = 2.2 * 900.0 / (33 * 1.254e6)


@dataclass(frozen=True)
class AggregatedModel:
    """Parameters ``a`` (1 per step), ``c`` (K per W and step) of equation (2), and
    ``e`` (K per W of draw heat and step) of the draw variant (0: the paper's model)."""

    a: float = DEFAULT_A
    c: float = DEFAULT_C
    e: float = 0.0

    def step(self, theta, theta_out, u, d=0.0):
        """theta one step later."""
        return theta + self.a * (theta - theta_out) + self.c * u + self.e * d

    def simulate(self, theta0, theta_out, u, d=None):
        """theta[0..N] from theta0 and the N values of theta_out, u (and the draw heat d, W)."""
        theta_out = np.asarray(theta_out, float)
        u = np.asarray(u, float)
        d = np.zeros(len(u)) if d is None else np.asarray(d, float)
        theta = np.empty(len(u) + 1)
        theta[0] = theta0
        for i in range(len(u)):
            theta[i + 1] = theta[i] + self.a * (theta[i] - theta_out[i]) + self.c * u[i] + self.e * d[i]
        return theta
