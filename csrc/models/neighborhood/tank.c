/*
 * tank.c - the DHW storage tank: 0.3 m3 in NBH_LAYERS equal layers,
 * numbered from the top (IDEAS' StorageTank, one-dimensional):
 *
 *   C_l der(T_i) = G_c (T_{i-1} - T_i) + G_c (T_{i+1} - T_i)         conduction (water, k A / dz)
 *                + UA/n (T_air - T_i)                                 losses, into the zone
 *                + m_hot c_p (T_{i+1} - T_i)                          draw-off: plug flow upwards,
 *                                                                     T_{n+1} = T_cold (entering layer n)
 *                + Q_mix,i - Q_mix,i-1                                buoyancy (below)
 *                + Q_hx / n_hx  for the layers of the heat exchanger
 *
 *   Q_mix,i = K_mix n^1.5 max(T_{i+1} - T_i, 0)   from layer i+1 up into layer i (the
 *             reference's fit, 24 W/K n^1.5 on a 390 l tank)
 *
 * Draw-off through a thermostatic mixing valve: the taps ask dhw l/min at
 * T_mix; the hot fraction from the energy balance with cold water is
 * f = (T_mix - T_cold)/(T_top - T_cold), all hot (f = 1) when the top is
 * below T_mix (the draw is then delivered cold).  m_hot = rho dhw/60000 f.
 * The valve's f is set at each 60 s instant from the top temperature then
 * and held for the minute (the top moves by a fraction of a kelvin per
 * minute except when the thermocline reaches it, and then the draw is
 * cold anyway); the layers then couple only to their neighbours, which
 * keeps the Newton matrix tridiagonal.  E_draw integrates m_hot c_p
 * (T_top - T_cold) with that f, so the tank's balance stays exact.
 *
 * The condenser charges the tank through an internal heat exchanger in the
 * lower half (layers HX_first..n, equal shares).  Why there and not a
 * charge into the top: the reference control is a hysteresis on the top
 * sensor; a top charge would lift that sensor within minutes and make the
 * heat pump short-cycle, whereas a lower heat exchanger heats the tank
 * from below and buoyancy carries the heat up, as in IDEAS' tank with an
 * internal heat exchanger.
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
#include "nbh.h"

#include <math.h>

static double layer_capacity(const double *p)
{
    return NBH_RHO_WATER * NBH_CP_WATER * p[P_V_TANK] / NBH_LAYERS;
}

double nbh_tank_hot_fraction(const double *p, double t_top)
{
    const double lift = p[P_T_MIX] - p[P_T_COLD];
    return t_top - p[P_T_COLD] > lift ? lift / (t_top - p[P_T_COLD]) : 1.0;
}

double nbh_tank_energy(const double *p, const double *xd)
{
    double s = 0.0;
    int i;
    for (i = 0; i < NBH_LAYERS; i++) {
        s += xd[XD_T_TANK + i] - p[P_T_COLD];
    }
    return s * layer_capacity(p);
}

void nbh_tank_derivatives(const double *p, double dhw_lpm, double hot_fraction, double q_hx, const double *xd,
                          double *dxd, double *q_loss)
{
    const double *t = xd + XD_T_TANK;
    double *dt = dxd + XD_T_TANK;
    const double c_layer = layer_capacity(p);
    const double area = p[P_V_TANK] / p[P_H_TANK];
    const double g_cond = p[P_K_WATER] * area / (p[P_H_TANK] / NBH_LAYERS);
    const double g_mix = p[P_K_MIX] * pow((double)NBH_LAYERS, 1.5);
    const double ua_layer = p[P_UA_TANK] / NBH_LAYERS;
    const int hx_first = (int)p[P_HX_FIRST];
    const double q_hx_layer = q_hx / (double)(NBH_LAYERS - hx_first + 1);
    const double t_cold = p[P_T_COLD];
    const double t_air = xd[XD_T_AIR];
    const double mc = NBH_RHO_WATER * dhw_lpm / 60000.0 * hot_fraction * NBH_CP_WATER;
    double loss = 0.0;
    int i;

    for (i = 0; i < NBH_LAYERS; i++) {
        const double below = i + 1 < NBH_LAYERS ? t[i + 1] : t_cold;
        double q = ua_layer * (t_air - t[i]) + mc * (below - t[i]);
        loss -= ua_layer * (t_air - t[i]);
        if (i > 0) {
            q += g_cond * (t[i - 1] - t[i]);
            /* buoyancy across the interface with the layer above */
            if (t[i] > t[i - 1]) {
                q -= g_mix * (t[i] - t[i - 1]);
            }
        }
        if (i + 1 < NBH_LAYERS) {
            q += g_cond * (t[i + 1] - t[i]);
            if (t[i + 1] > t[i]) {
                q += g_mix * (t[i + 1] - t[i]);
            }
        }
        if (i + 1 >= hx_first) {
            q += q_hx_layer;
        }
        dt[i] = q / c_layer;
    }
    *q_loss = loss;
    dxd[XD_E_TANK_LOSS] = loss / NBH_J_PER_KWH;
    dxd[XD_E_DRAW] = mc * (t[0] - t_cold) / NBH_J_PER_KWH;
}
