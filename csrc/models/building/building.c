/*
 * building.c - the equations of the shared three-zone building part (see
 * building.h for the geometry, the equations and the state order), used by
 * the "building" and "hydronic" models.
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
#include "building.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define J_PER_KWH 3.6e6

enum { CONS_EXT, CONS_INT, CONS_FLOOR, CONS_ROOF, N_CONS };
enum { OUT_AIR, OUT_GROUND, OUT_ZONE };
enum { SURF_S, SURF_N, SURF_W, SURF_E, SURF_H, N_SURF };
enum { AREA_FACADE, AREA_END, AREA_PLAN };

/* Tilt and azimuth (0 south, 90 west) of the surfaces the sun falls on. */
static const double surf_tilt[N_SURF] = {90.0, 90.0, 90.0, 90.0, 0.0};
static const double surf_azimuth[N_SURF] = {0.0, 180.0, 90.0, -90.0, 0.0};

/* Layers of each construction from inside: first parameter (d, lambda,
 * rho, c follow it in the list) and number of cells; cells sum to BLD_NC. */
typedef struct layer {
    int p_first;
    int cells;
} layer;
static const layer cons_layers[N_CONS][4] = {
    {{P_EXT_PL_D, 1}, {P_EXT_BI_D, 3}, {P_EXT_IN_D, 3}, {P_EXT_BO_D, 2}},
    {{P_INT_PL_D, 1}, {P_INT_BR_D, 7}, {P_INT_PL_D, 1}, {0, 0}},
    {{P_FL_SC_D, 2}, {P_FL_CO_D, 2}, {P_FL_IN_D, 2}, {P_FL_SO_D, 3}},
    {{P_RF_PL_D, 1}, {P_RF_CO_D, 3}, {P_RF_IN_D, 4}, {P_RF_ME_D, 1}},
};

/* The 16 constructions, in the slot order of building.h's level lists. */
typedef struct wall_def {
    int zone, slot, cons, outside, other_zone, surf, area;
} wall_def;
static const wall_def wall_defs[BLD_WALLS] = {
    {0, 0, CONS_EXT, OUT_AIR, -1, SURF_S, AREA_FACADE},
    {0, 1, CONS_EXT, OUT_AIR, -1, SURF_N, AREA_FACADE},
    {0, 2, CONS_EXT, OUT_AIR, -1, SURF_W, AREA_END},
    {0, 3, CONS_FLOOR, OUT_GROUND, -1, SURF_H, AREA_PLAN},
    {0, 4, CONS_ROOF, OUT_AIR, -1, SURF_H, AREA_PLAN},
    {0, 5, CONS_INT, OUT_ZONE, 1, SURF_H, AREA_END},
    {1, 0, CONS_EXT, OUT_AIR, -1, SURF_S, AREA_FACADE},
    {1, 1, CONS_EXT, OUT_AIR, -1, SURF_N, AREA_FACADE},
    {1, 2, CONS_FLOOR, OUT_GROUND, -1, SURF_H, AREA_PLAN},
    {1, 3, CONS_ROOF, OUT_AIR, -1, SURF_H, AREA_PLAN},
    {1, 4, CONS_INT, OUT_ZONE, 2, SURF_H, AREA_END},
    {2, 0, CONS_EXT, OUT_AIR, -1, SURF_S, AREA_FACADE},
    {2, 1, CONS_EXT, OUT_AIR, -1, SURF_N, AREA_FACADE},
    {2, 2, CONS_EXT, OUT_AIR, -1, SURF_E, AREA_END},
    {2, 3, CONS_FLOOR, OUT_GROUND, -1, SURF_H, AREA_PLAN},
    {2, 4, CONS_ROOF, OUT_AIR, -1, SURF_H, AREA_PLAN},
};

static const int zone_base[BLD_ZONES] = {BLD_Z1_BASE, BLD_Z2_BASE, BLD_Z3_BASE};
static const int zone_k[BLD_ZONES] = {BLD_Z1_K, BLD_Z2_K, BLD_Z3_K};
static const int p_a_win[BLD_ZONES] = {P_A_WIN1, P_A_WIN2, P_A_WIN3};

typedef struct wall {
    const wall_def *def;
    int idx[BLD_NC];     /* state index of each cell */
    double C[BLD_NC];    /* J/K */
    double G[BLD_NC - 1]; /* W/K between cells j and j+1 */
    double G_in;         /* W/K, zone air to cell 1 */
    double G_out;        /* W/K, last cell to the outside boundary */
    double sun_gain;     /* alpha * A (W per W/m2), OUT_AIR only */
    double sun_temp;     /* alpha / h_out (K per W/m2), OUT_AIR only */
} wall;

struct bld_data {
    pyctrl_weather weather;
    wall walls[BLD_WALLS];
    double C_air[BLD_ZONES], C_furn, G_furn;
    double G_leak[BLD_ZONES]; /* window U*A plus ventilation, W/K */
    double win_gain[BLD_ZONES]; /* g * A_win */
    double T_ground;
    double albedo;
    /* Weather and irradiance at the last t asked for.  CVODE evaluates the
     * right-hand side many times at one t (Newton iterations, the
     * difference-quotient Jacobian); the sun and the table lookups depend
     * on t only, so they are kept.  Written through a const pointer: the
     * block was malloc'd non-const by bld_setup and the values are a pure
     * function of t, so callers cannot tell. */
    double cache_t;
    int cache_valid;
    pyctrl_weather_point wp;
    double irr[N_SURF];
};

static int check_positive(const double *p, int index, const char *name, char *err, int cap)
{
    if (!(p[index] > 0.0) || !isfinite(p[index])) {
        snprintf(err, (size_t)cap, "parameter %s must be > 0, got %g", name, p[index]);
        return -1;
    }
    return 0;
}

/* Parameter names for messages, from the same list as the table. */
#define BLD_NAME_(id, name, unit, start, desc) name,
static const char *const param_names[BLD_NP] = {BLD_PARAMS(BLD_NAME_)};

static int build_wall(const double *p, const wall_def *def, wall *w, char *err, int cap)
{
    const double width = p[P_ZONE_WIDTH], depth = p[P_ZONE_DEPTH], height = p[P_ZONE_HEIGHT];
    double area, dx[BLD_NC], lambda[BLD_NC];
    int i, j = 0, c;

    w->def = def;
    switch (def->area) {
    case AREA_FACADE:
        area = width * height;
        if (def->surf == SURF_S) {
            area -= p[p_a_win[def->zone]];
            if (!(area > 0.0)) {
                snprintf(err, (size_t)cap, "parameter %s = %g m2 leaves no south wall of zone %d (facade %g m2)",
                         param_names[p_a_win[def->zone]], p[p_a_win[def->zone]], def->zone + 1, width * height);
                return -1;
            }
        }
        break;
    case AREA_END:
        area = depth * height;
        break;
    default:
        area = width * depth;
        break;
    }
    for (i = 0; i < 4; i++) {
        const layer *l = &cons_layers[def->cons][i];
        for (c = 0; c < l->cells; c++, j++) {
            dx[j] = p[l->p_first] / l->cells;
            lambda[j] = p[l->p_first + 1];
            w->C[j] = p[l->p_first + 2] * p[l->p_first + 3] * dx[j] * area;
        }
    }
    for (j = 0; j < BLD_NC; j++) {
        w->idx[j] = BLD_NODE_INDEX(zone_base[def->zone], zone_k[def->zone], def->slot, j + 1);
    }
    for (j = 0; j + 1 < BLD_NC; j++) {
        w->G[j] = area / (0.5 * dx[j] / lambda[j] + 0.5 * dx[j + 1] / lambda[j + 1]);
    }
    w->G_in = area / (1.0 / p[P_H_IN] + 0.5 * dx[0] / lambda[0]);
    switch (def->outside) {
    case OUT_AIR:
        w->G_out = area / (1.0 / p[P_H_OUT] + 0.5 * dx[BLD_NC - 1] / lambda[BLD_NC - 1]);
        w->sun_temp = (def->cons == CONS_ROOF ? p[P_ALPHA_ROOF] : p[P_ALPHA_WALL]) / p[P_H_OUT];
        w->sun_gain = w->sun_temp * p[P_H_OUT] * area;
        break;
    case OUT_GROUND:
        w->G_out = area / (0.5 * dx[BLD_NC - 1] / lambda[BLD_NC - 1]);
        break;
    default:
        w->G_out = area / (1.0 / p[P_H_IN] + 0.5 * dx[BLD_NC - 1] / lambda[BLD_NC - 1]);
        break;
    }
    (void)err;
    (void)cap;
    return 0;
}

int bld_setup(const double *p, const char *weather_path, bld_data **data, char *err, int err_cap)
{
    /* Parameters that divide or size something must be positive. */
    static const int positive[] = {P_ZONE_WIDTH, P_ZONE_DEPTH, P_ZONE_HEIGHT, P_H_IN, P_H_OUT, P_RHO_CP_AIR,
                                   P_C_FURN, P_G_FURN};
    bld_data *d;
    size_t i;
    int z;

    *data = NULL;
    for (i = 0; i < sizeof positive / sizeof positive[0]; i++) {
        if (check_positive(p, positive[i], param_names[positive[i]], err, err_cap) != 0) {
            return -1;
        }
    }
    for (i = P_EXT_PL_D; i <= P_RF_ME_C; i++) {
        if (check_positive(p, (int)i, param_names[i], err, err_cap) != 0) {
            return -1;
        }
    }
    for (z = 0; z < BLD_ZONES; z++) {
        if (!(p[p_a_win[z]] >= 0.0)) {
            snprintf(err, (size_t)err_cap, "parameter %s must be >= 0, got %g", param_names[p_a_win[z]],
                     p[p_a_win[z]]);
            return -1;
        }
    }
    d = calloc(1, sizeof *d);
    if (d == NULL) {
        snprintf(err, (size_t)err_cap, "out of memory for the building data");
        return -1;
    }
    if (weather_path != NULL && weather_path[0] != '\0') {
        if (pyctrl_weather_read(weather_path, &d->weather, err, err_cap) != 0) {
            free(d);
            return -1;
        }
    } else {
        pyctrl_weather_analytic a;
        a.T_mean = p[P_W_T_MEAN];
        a.T_year_amp = p[P_W_T_YEAR];
        a.T_day_amp = p[P_W_T_DAY];
        a.clearness = p[P_W_CLEAR];
        pyctrl_weather_set_analytic(&d->weather, p[P_W_LAT], p[P_W_LON], p[P_W_TZ], &a);
    }
    for (i = 0; i < BLD_WALLS; i++) {
        if (build_wall(p, &wall_defs[i], &d->walls[i], err, err_cap) != 0) {
            bld_teardown(d);
            return -1;
        }
    }
    for (z = 0; z < BLD_ZONES; z++) {
        const double volume = p[P_ZONE_WIDTH] * p[P_ZONE_DEPTH] * p[P_ZONE_HEIGHT];
        d->C_air[z] = p[P_RHO_CP_AIR] * volume;
        d->G_leak[z] = p[P_U_WIN] * p[p_a_win[z]] + p[P_RHO_CP_AIR] * volume * p[P_N_VENT] / 3600.0;
        d->win_gain[z] = p[P_G_WIN] * p[p_a_win[z]];
    }
    d->C_furn = p[P_C_FURN];
    d->G_furn = p[P_G_FURN];
    d->T_ground = p[P_T_GROUND];
    d->albedo = p[P_ALBEDO];
    *data = d;
    return 0;
}

void bld_teardown(bld_data *data)
{
    if (data == NULL) {
        return;
    }
    pyctrl_weather_clear(&data->weather);
    free(data);
}

void bld_initial_state(const bld_data *d, const double *p, double t0, double *x)
{
    pyctrl_weather_point wp;
    int i, j, z;
    /* Zones at T_start and every construction on its steady conduction
     * profile between T_start and its outer boundary (outdoor air at t0,
     * ground, or the next zone): a uniform 20 degC soil and facade would
     * spend the first days of every run cooling down. */
    pyctrl_weather_at(&d->weather, t0, &wp);
    for (z = 0; z < BLD_ZONES; z++) {
        x[zone_base[z]] = p[P_T_START];
        x[zone_base[z] + 1] = p[P_T_START];
    }
    for (i = 0; i < BLD_WALLS; i++) {
        const wall *w = &d->walls[i];
        const double T_b = w->def->outside == OUT_AIR ? wp.T_dry
                           : w->def->outside == OUT_GROUND ? d->T_ground : p[P_T_START];
        double r_total = 1.0 / w->G_in + 1.0 / w->G_out, r = 1.0 / w->G_in;
        for (j = 0; j + 1 < BLD_NC; j++) {
            r_total += 1.0 / w->G[j];
        }
        for (j = 0; j < BLD_NC; j++) {
            x[w->idx[j]] = p[P_T_START] + (T_b - p[P_T_START]) * r / r_total;
            if (j + 1 < BLD_NC) {
                r += 1.0 / w->G[j];
            }
        }
    }
    x[BLD_X_E_SUN] = 0.0;
    x[BLD_X_E_OUT] = 0.0;
}

/* Weather and plane irradiances at t, from the cache when t repeats. */
static const bld_data *weather_at(const bld_data *d, double t)
{
    bld_data *m = (bld_data *)d; /* see the cache comment in struct bld_data */
    if (!m->cache_valid || m->cache_t != t) {
        pyctrl_sun sun;
        int s;
        pyctrl_weather_at(&m->weather, t, &m->wp);
        pyctrl_sun_position(m->weather.latitude, m->weather.longitude, m->weather.time_zone, t, &sun);
        for (s = 0; s < N_SURF; s++) {
            m->irr[s] = pyctrl_surface_irradiance(&sun, &m->wp, surf_tilt[s], surf_azimuth[s], m->albedo);
        }
        m->cache_t = t;
        m->cache_valid = 1;
    }
    return m;
}

void bld_derivatives(const bld_data *d, const double *p, double t, const double *x, const double *q_zone,
                     double *dx)
{
    const double T_out = weather_at(d, t)->wp.T_dry;
    double q_air[BLD_ZONES]; /* heat into each zone's air, W */
    double sun = 0.0, out = 0.0; /* W */
    int i, j, z;
    (void)p;

    for (z = 0; z < BLD_ZONES; z++) {
        q_air[z] = q_zone[z];
    }
    for (i = 0; i < BLD_WALLS; i++) {
        const wall *w = &d->walls[i];
        const int *ix = w->idx;
        const double T_air = x[zone_base[w->def->zone]];
        double q_prev, q_next, q_o;
        /* Heat into the last cell from outside. */
        switch (w->def->outside) {
        case OUT_AIR: {
            const double irr = d->irr[w->def->surf];
            q_o = w->G_out * (T_out + w->sun_temp * irr - x[ix[BLD_NC - 1]]);
            sun += w->sun_gain * irr;
            out += w->sun_gain * irr - q_o; /* absorbed but not conducted in: lost outside */
            break;
        }
        case OUT_GROUND:
            q_o = w->G_out * (d->T_ground - x[ix[BLD_NC - 1]]);
            out -= q_o;
            break;
        default: {
            const int other = zone_base[w->def->other_zone];
            q_o = w->G_out * (x[other] - x[ix[BLD_NC - 1]]);
            q_air[w->def->other_zone] -= q_o;
            break;
        }
        }
        q_prev = w->G_in * (T_air - x[ix[0]]);
        q_air[w->def->zone] -= q_prev;
        for (j = 0; j < BLD_NC; j++) {
            q_next = j + 1 < BLD_NC ? w->G[j] * (x[ix[j]] - x[ix[j + 1]]) : -q_o;
            dx[ix[j]] = (q_prev - q_next) / w->C[j];
            q_prev = q_next;
        }
    }
    for (z = 0; z < BLD_ZONES; z++) {
        const int a = zone_base[z];
        const double q_leak = d->G_leak[z] * (T_out - x[a]);
        const double q_furn = d->G_furn * (x[a + 1] - x[a]);
        const double q_win = d->win_gain[z] * d->irr[SURF_S];
        out -= q_leak;
        sun += q_win;
        dx[a] = (q_air[z] + q_leak + q_furn) / d->C_air[z];
        dx[a + 1] = (q_win - q_furn) / d->C_furn;
    }
    dx[BLD_X_E_SUN] = sun / J_PER_KWH;
    dx[BLD_X_E_OUT] = out / J_PER_KWH;
}

double bld_stored_energy(const bld_data *d, const double *x)
{
    double u = 0.0;
    int i, j, z;
    for (i = 0; i < BLD_WALLS; i++) {
        for (j = 0; j < BLD_NC; j++) {
            u += d->walls[i].C[j] * x[d->walls[i].idx[j]];
        }
    }
    for (z = 0; z < BLD_ZONES; z++) {
        u += d->C_air[z] * x[zone_base[z]] + d->C_furn * x[zone_base[z] + 1];
    }
    return u / J_PER_KWH;
}

void bld_outputs(const bld_data *d, const double *p, double t, const double *x, double *out)
{
    const bld_data *w = weather_at(d, t);
    int z;
    (void)p;
    out[O_T1] = x[BLD_X_AIR1];
    out[O_T2] = x[BLD_X_AIR2];
    out[O_T3] = x[BLD_X_AIR3];
    out[O_T_OUT] = w->wp.T_dry;
    out[O_GHI] = w->wp.ghi;
    out[O_DNI] = w->wp.dni;
    out[O_DHI] = w->wp.dhi;
    out[O_I_SOUTH] = w->irr[SURF_S];
    out[O_Q_SUN_WIN] = 0.0;
    for (z = 0; z < BLD_ZONES; z++) {
        out[O_Q_SUN_WIN] += d->win_gain[z] * w->irr[SURF_S];
    }
    out[O_E_SUN] = x[BLD_X_E_SUN];
    out[O_E_OUT] = x[BLD_X_E_OUT];
    out[O_U_BLD] = bld_stored_energy(d, x);
}
