/*
 * inverter.c - PV inverter protection (EN 50438 as in the reference): an
 * inverter disconnects when the voltage at its connection exceeds V_trip
 * (253 V), stays off t_off (300 s), then reconnects and checks again.
 *
 * Evaluated at the model's 60 s instants, in this order:
 *   1. inverters whose off time is over reconnect;
 *   2. the feeder is solved with every connected inverter producing;
 *   3. every connected inverter with PV power available that sees more
 *      than V_trip disconnects, all at once (each measures its own
 *      terminal independently, so none waits for another's trip).
 * A reconnecting inverter that still sees an overvoltage trips again at
 * once, which counts as a new trip.  One with no PV power (night) is not
 * connected to anything that could trip.
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
#include "nbh.h"

void nbh_inverters_reconnect(double t, double *pv_on, const double *off_until)
{
    int k;
    for (k = 0; k < NBH_N; k++) {
        /* The instants are multiples of 60 s and t_off is 300 s, so the
         * comparison is exact; the slack only absorbs a non-integer t_off. */
        if (pv_on[k] == 0.0 && t >= off_until[k] - 1e-6) {
            pv_on[k] = 1.0;
        }
    }
}

int nbh_inverters_check(const double *p, double t, const double *v_nodes, const double *p_avail, double *pv_on,
                        double *off_until)
{
    int k, trips = 0;
    for (k = 0; k < NBH_N; k++) {
        if (pv_on[k] != 0.0 && p_avail[k] > 0.0 && v_nodes[k + 1] > p[P_V_TRIP]) {
            pv_on[k] = 0.0;
            off_until[k] = t + p[P_T_OFF];
            trips++;
        }
    }
    return trips;
}
