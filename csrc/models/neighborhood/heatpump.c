/*
 * heatpump.c - the modulating air-to-water heat pump of one dwelling: its
 * performance map and its operating point in either mode.
 *
 * Performance map.  The reference gives six full-load COPs computed from
 * IDEAS' Daikin Altherma tables (water = the condenser's leaving water):
 *
 *   water 35 degC:  3.17 at 2 degC outdoor, 3.82 at 7 degC
 *   water 50 degC:  1.77 at -10, 2.18 at 2, 2.59 at 7, 3.28 at 18 degC
 *
 * The map passes through all six and claims nothing they do not support:
 * where it leaves them it takes the lower of two extrapolations or holds
 * the last figure (the previous map extrapolated a Carnot fraction, which
 * gave COP 6.3 at 35/18 degC and the cap of 6 at small lifts):
 *
 *   50 degC line   piecewise linear in T_out through its four points; below
 *                  -10 degC the first segment's slope carries on (it falls
 *                  faster than a constant Carnot fraction would).
 *   35 degC line   two points only.  Elsewhere the lower of (a) the 50 degC
 *                  line times the ratio COP35/COP50 of the figures (1.454
 *                  at 2, 1.475 at 7 degC, held beyond), which keeps the
 *                  four-point line's shape (defrost near 2 degC), and (b) the
 *                  Carnot COP times the figures' Carnot fraction (0.339 at
 *                  2, 0.347 at 7 degC, interpolated between, held beyond).
 *                  Below 2 degC (b) is lower (2.33 against 2.57 at -10
 *                  degC), above 7 degC (a) is (4.28 against 4.65 at 12
 *                  degC, 4.84 against 6.29 at 18).
 *   35..50 degC    1/COP (electricity per unit of heat) linear in the water
 *                  temperature between the lines, as it nearly is for a
 *                  Carnot cycle (1/COP_C = 1 - T_out/T_w).  A chord of the
 *                  COP itself would lie above the convex curve (3.21
 *                  against 3.09 at 42.5/7 degC).
 *   above 50 degC  the 50 degC COP scaled by the Carnot COP of the actual
 *                  lift and by a Carnot fraction that keeps falling with the
 *                  water temperature at the rate the figures show between
 *                  35 and 50 degC at 2 degC outdoor, the steeper of the two
 *                  outdoor temperatures both lines have (0.31 %/K; at 7 degC
 *                  it is 0.05 %/K).  No linear extrapolation: that would
 *                  reach COP 1 near 72 degC, which no unit shows.
 *   below 35 degC  held at the 35 degC value (no figure below 35 degC).
 *   above 18 degC  held at the 18 degC value (no figure above 18 degC).
 *   floor          COP >= 1.
 *
 * The COP falls with the water temperature and rises with the outdoor
 * temperature everywhere (tests/test_heatpump_map.py checks it), and its
 * highest value is COP(35, 18) = 4.84: no cap is needed.
 *
 * Operating point (held for one 60 s interval, see nbh.h).  The water
 * circulates at m_hp (kg/s) through the condenser and either the tank's
 * coil or the floor-heating pipes, and T_cond is the water leaving the
 * condenser, never below T_cond_min (the lowest water line of the map).
 *
 *   DHW mode: Q_nom into the tank's coil, which spans layers hx_first..10
 *     and gives each an equal share (tank.c).  For heat to flow into every
 *     one of them, the water must still be warmer than the warmest when it
 *     leaves the coil, by the share's own film difference Q/UA_hx
 *     (= Q_layer/UA_layer); along the coil it has cooled by Q/(m_hp c_p):
 *
 *         T_cond = max(T_hx layers) + Q/(m_hp c_p) + Q/UA_hx
 *
 *     (6.1 K at Q_nom with the defaults).  For a coil over layers of one
 *     temperature a log-mean model gives Q/(eps m_hp c_p) = 5.0 K, so this
 *     is an upper bound for a stratified tank: a real coil gives more of its
 *     heat to the colder layers at a lower water temperature.  No charging
 *     once T_cond would exceed T_cond_max (the unit's own high limit).
 *   FH mode: Q = demand * Q_nom into the slab, a single temperature, so the
 *     effectiveness model is exact: T_cond = T_slab + Q/(eps_fh m_hp c_p),
 *     eps_fh = 1 - exp(-UA_fh/(m_hp c_p)).
 *   P_el = Q / COP(T_cond, T_out).
 * Q_nom 2.6 kW gives about 1.2 kW electric at 50 degC water in March (the
 * reference's P_nom of the bidding and MPC studies).  Under the reference's
 * 53-55 degC hysteresis the condenser runs at about 54 degC (heat-weighted),
 * so a charging unit draws 1.3-1.6 kW.
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
#include "nbh.h"

#include <math.h>

#define KELVIN 273.15
#define T_LOW 35.0  /* degC, the map's two water lines */
#define T_HIGH 50.0
#define T_OUT_MAX 18.0 /* degC, warmest outdoor figure */

typedef struct map_point {
    double t_out;
    double cop;
} map_point;

static const map_point line50[] = {{-10.0, 1.77}, {2.0, 2.18}, {7.0, 2.59}, {18.0, 3.28}};
#define N50 ((int)(sizeof line50 / sizeof line50[0]))
static const map_point line35[] = {{2.0, 3.17}, {7.0, 3.82}}; /* at line50[1], line50[2] */

static double cop50(double t_out)
{
    int i;
    for (i = 1; i < N50 - 1 && t_out > line50[i].t_out; i++) {
    }
    /* segment i-1..i; below the first point the first segment carries on */
    return line50[i - 1].cop + (t_out - line50[i - 1].t_out) * (line50[i].cop - line50[i - 1].cop) /
                                   (line50[i].t_out - line50[i - 1].t_out);
}

/* Fraction of the Carnot COP a figure reaches. */
static double eta(double t_water, const map_point *pt)
{
    return pt->cop * (t_water - pt->t_out) / (t_water + KELVIN);
}

/* Fall of the Carnot fraction per kelvin of water above 50 degC: the
 * figures' own between 35 and 50 degC at 2 degC outdoor,
 * 1 - (2.18 * 48/323.15) / (3.17 * 33/308.15), per 15 K. */
static double eta_fall_per_k(void)
{
    return (1.0 - eta(T_HIGH, &line50[1]) / eta(T_LOW, &line35[0])) / (T_HIGH - T_LOW);
}

/* The 35 degC line at t_out <= 18 degC (see the header). */
static double cop35(double t_out, double c50)
{
    const double r0 = line35[0].cop / line50[1].cop, r1 = line35[1].cop / line50[2].cop;
    const double e0 = eta(T_LOW, &line35[0]), e1 = eta(T_LOW, &line35[1]);
    double w = (t_out - line35[0].t_out) / (line35[1].t_out - line35[0].t_out), by_ratio, by_carnot;
    w = w < 0.0 ? 0.0 : (w > 1.0 ? 1.0 : w);
    by_ratio = (r0 + w * (r1 - r0)) * c50;
    by_carnot = (e0 + w * (e1 - e0)) * (T_LOW + KELVIN) / (T_LOW - t_out);
    return by_ratio < by_carnot ? by_ratio : by_carnot;
}

double nbh_cop(double t_cond, double t_out)
{
    const double to = t_out < T_OUT_MAX ? t_out : T_OUT_MAX;
    const double c50 = cop50(to);
    double cop;
    if (t_cond <= T_HIGH) {
        const double c35 = cop35(to, c50);
        const double w = t_cond <= T_LOW ? 0.0 : (t_cond - T_LOW) / (T_HIGH - T_LOW);
        cop = 1.0 / (1.0 / c35 + w * (1.0 / c50 - 1.0 / c35));
    } else {
        const double carnot = ((t_cond + KELVIN) / (t_cond - to)) / ((T_HIGH + KELVIN) / (T_HIGH - to));
        const double fraction = 1.0 - eta_fall_per_k() * (t_cond - T_HIGH);
        cop = c50 * carnot * (fraction > 0.0 ? fraction : 0.0);
    }
    return cop > 1.0 ? cop : 1.0;
}

void nbh_hp_operating_point(const double *p, const double *xd, double t_out, double fh_fraction, nbh_hp *hp)
{
    const int first = (int)p[P_HX_FIRST];
    const double mc = p[P_M_HP] * NBH_CP_WATER;
    const double eps_fh = 1.0 - exp(-p[P_UA_FH] / mc);
    double warmest = xd[XD_T_TANK + first - 1], t;
    int i;
    for (i = first; i < NBH_LAYERS; i++) {
        if (xd[XD_T_TANK + i] > warmest) {
            warmest = xd[XD_T_TANK + i];
        }
    }

    t = warmest + p[P_Q_NOM] / mc + p[P_Q_NOM] / p[P_UA_HX];
    hp->t_cond_dhw = t > p[P_T_COND_MIN] ? t : p[P_T_COND_MIN];
    hp->cop_dhw = nbh_cop(hp->t_cond_dhw, t_out);
    hp->q_dhw = hp->t_cond_dhw < p[P_T_COND_MAX] ? p[P_Q_NOM] : 0.0;
    hp->p_dhw = hp->q_dhw / hp->cop_dhw;

    hp->q_fh = fh_fraction * p[P_Q_NOM];
    t = xd[XD_T_SLAB] + hp->q_fh / (eps_fh * mc);
    hp->t_cond_fh = t > p[P_T_COND_MIN] ? t : p[P_T_COND_MIN];
    hp->cop_fh = nbh_cop(hp->t_cond_fh, t_out);
    hp->p_fh = hp->q_fh / hp->cop_fh;
}
