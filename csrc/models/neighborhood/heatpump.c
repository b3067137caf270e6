/*
 * heatpump.c - the modulating air-to-water heat pump of one dwelling: its
 * performance map and its operating point in either mode.
 *
 * Performance map.  The reference gives full-load COPs computed from
 * IDEAS' Daikin Altherma tables:
 *
 *   water 35 degC:  3.17 at 2 degC outdoor, 3.82 at 7 degC
 *   water 50 degC:  1.77 at -10, 2.18 at 2, 2.59 at 7, 3.28 at 18 degC
 *
 * Written as a fraction of the Carnot COP, eta = COP (T_w - T_out)/T_w[K],
 * these all lie between 0.32 and 0.35, so the map interpolates eta
 * (piecewise linear in outdoor temperature on each water line, linear
 * between the lines, held constant outside the table) and multiplies by
 * the Carnot COP of the actual temperatures.  That reproduces the six
 * figures exactly and extrapolates to the 55-75 degC a hot tank needs the
 * way a real compressor degrades (through the lift), not linearly.  The
 * lift is bounded below by dT_lift_min and the COP above by COP_max, so a
 * warm summer day with a cold tank bottom stays physical.
 *
 * Operating point (held for one 60 s interval, see nbh.h):
 *   DHW mode: full nominal heat Q_nom into the tank's heat exchanger, the
 *     condenser dT_hx above the mean heat-exchanger layer; none once the
 *     condenser would exceed T_cond_max (the unit's own high limit).
 *   FH mode: Q = demand * Q_nom into the slab, condenser dT_fh above it.
 *   P_el = Q / COP(T_cond, T_out).
 * Q_nom 2.6 kW gives about 1.2 kW electric while charging a tank at 50 degC
 * in March (the reference's P_nom of the bidding and MPC studies).
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
#include "nbh.h"

#define KELVIN 273.15

typedef struct map_point {
    double t_out;
    double cop;
} map_point;

static const map_point line35[] = {{2.0, 3.17}, {7.0, 3.82}};
static const map_point line50[] = {{-10.0, 1.77}, {2.0, 2.18}, {7.0, 2.59}, {18.0, 3.28}};

static double carnot_fraction(double t_water, const map_point *pt)
{
    return pt->cop * (t_water - pt->t_out) / (t_water + KELVIN);
}

/* eta on one water line at t_out: piecewise linear, constant beyond the ends. */
static double line_eta(double t_water, const map_point *line, int n, double t_out)
{
    int i;
    if (t_out <= line[0].t_out) {
        return carnot_fraction(t_water, &line[0]);
    }
    for (i = 1; i < n; i++) {
        if (t_out <= line[i].t_out) {
            double e0 = carnot_fraction(t_water, &line[i - 1]);
            double e1 = carnot_fraction(t_water, &line[i]);
            double w = (t_out - line[i - 1].t_out) / (line[i].t_out - line[i - 1].t_out);
            return e0 + w * (e1 - e0);
        }
    }
    return carnot_fraction(t_water, &line[n - 1]);
}

double nbh_cop(const double *p, double t_cond, double t_out)
{
    double e35 = line_eta(35.0, line35, (int)(sizeof line35 / sizeof line35[0]), t_out);
    double e50 = line_eta(50.0, line50, (int)(sizeof line50 / sizeof line50[0]), t_out);
    double w = (t_cond - 35.0) / 15.0;
    double lift = t_cond - t_out;
    double cop;
    w = w < 0.0 ? 0.0 : (w > 1.0 ? 1.0 : w);
    if (lift < p[P_DT_LIFT_MIN]) {
        lift = p[P_DT_LIFT_MIN];
    }
    cop = (e35 + w * (e50 - e35)) * (t_cond + KELVIN) / lift;
    return cop < p[P_COP_MAX] ? cop : p[P_COP_MAX];
}

void nbh_hp_operating_point(const double *p, const double *xd, double t_out, double fh_fraction, nbh_hp *hp)
{
    const int first = (int)p[P_HX_FIRST];
    double mean = 0.0;
    int i;
    for (i = first - 1; i < NBH_LAYERS; i++) {
        mean += xd[XD_T_TANK + i];
    }
    mean /= (double)(NBH_LAYERS - first + 1);

    hp->t_cond_dhw = mean + p[P_DT_HX];
    hp->cop_dhw = nbh_cop(p, hp->t_cond_dhw, t_out);
    hp->q_dhw = hp->t_cond_dhw < p[P_T_COND_MAX] ? p[P_Q_NOM] : 0.0;
    hp->p_dhw = hp->q_dhw / hp->cop_dhw;

    hp->t_cond_fh = xd[XD_T_SLAB] + p[P_DT_FH];
    hp->cop_fh = nbh_cop(p, hp->t_cond_fh, t_out);
    hp->q_fh = fh_fraction * p[P_Q_NOM];
    hp->p_fh = hp->q_fh / hp->cop_fh;
}
