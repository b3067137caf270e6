/*
 * hydronic/model.c - model "hydronic": the three-zone building of
 * building.h (shared equations, not a copy) heated by a hydronic system,
 * the second plant of the coupling benchmark (issue #4).
 *
 * A modulating heat generator (boiler) with a water volume feeds a supply
 * main (NP finite volumes), three radiators in parallel (NR segments
 * each, one valve per zone) and a return main (NP volumes) back to it.
 * Water flow (upwind finite volumes, cp_w = specific heat of water):
 *   m_z   = clamp(y_z, 0, 1) * m_nom                  valve of zone z, kg/s
 *   m     = m_1 + m_2 + m_3                           through generator and mains
 *   Q_gen = Q_gen_max * clamp((T_sup_set - T_gen) / dT_gen, 0, 1)
 *   C_gen der(T_gen) = Q_gen + m cp_w (T_ret,NP - T_gen) - UA_gen (T_gen - T_plant)
 *   C_p/NP der(T_sup,i) = m cp_w (T_sup,i-1 - T_sup,i) - UA_p/NP (T_sup,i - T_plant), T_sup,0 = T_gen
 *   C_r/NR der(T_rz,j)  = m_z cp_w (T_rz,j-1 - T_rz,j) - Q_rz,j,  T_rz,0 = T_sup,NP
 *   Q_rz,j = Q_rad_nom/NR * sign(dT) |dT / dT_nom|^n_rad, dT = T_rz,j - T_air,z   (EN 442)
 *   C_p/NP der(T_ret,i) = m cp_w (T_ret,i-1 - T_ret,i) - UA_p/NP (T_ret,i - T_plant),
 *           T_ret,0 = sum_z m_z T_rz,NR / m   (mixing at the return manifold)
 * The radiator heat goes to the zone air (all convective: a simplification).
 * Mass is conserved by construction (the branch flows sum to m), so the
 * enthalpy flows telescope and the only sources and sinks are Q_gen, the
 * radiator outputs and the losses to the plant room, which are added to
 * the building's E_out:  E_heat + E_sun - E_out = U(t) - U(0).
 *
 * Measurements: T1, T2, T3 (zone air).  Commands: y1, y2, y3 (valves).
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
#include "../building/building.h"

#include <math.h>
#include <stddef.h>
#include <stdio.h>

#define NP 2 /* volumes per main */
#define NR 3 /* segments per radiator */

#define HYD_PARAMS(X)                                                                                      \
    X(P_T_SUP_SET, "T_sup_set", "degC", 65.0, "Supply temperature set-point of the generator")             \
    X(P_Q_GEN_MAX, "Q_gen_max", "W", 9000.0, "Maximum heat output of the generator")                       \
    X(P_DT_GEN, "dT_gen", "K", 2.0, "Proportional band of the generator's modulation")                     \
    X(P_C_GEN, "C_gen", "J/K", 2.1e5, "Heat capacity of the generator (water volume and metal)")           \
    X(P_UA_GEN, "UA_gen", "W/K", 3.0, "Jacket loss coefficient of the generator to the plant room")        \
    X(P_T_PLANT, "T_plant", "degC", 15.0, "Plant room temperature (around generator and mains)")           \
    X(P_C_PIPE, "C_pipe", "J/K", 3.0e4, "Heat capacity of each main (supply, return; water and steel)")    \
    X(P_UA_PIPE, "UA_pipe", "W/K", 4.0, "Heat loss coefficient of each main to the plant room")            \
    X(P_CP_W, "cp_w", "J/(kg.K)", 4184.0, "Specific heat of water")                                        \
    X(P_M_NOM, "m_nom", "kg/s", 0.06, "Water flow through a radiator with its valve fully open")           \
    X(P_Q_RAD_NOM, "Q_rad_nom", "W", 2500.0, "Radiator nominal output at dT_nom (EN 442)")                 \
    X(P_DT_NOM, "dT_nom", "K", 50.0, "Radiator nominal excess temperature (75/65/20 degC)")                \
    X(P_N_RAD, "n_rad", "1", 1.3, "Radiator exponent (EN 442)")                                            \
    X(P_C_RAD, "C_rad", "J/K", 6.0e4, "Heat capacity of each radiator (water and metal)")                  \
    X(P_T_WATER_START, "T_water_start", "degC", 40.0, "Initial temperature of all water volumes")

#define HYD_ENUM_(id, name, unit, start, desc) id,
enum { P_HYD_BEFORE_ = BLD_NP - 1, HYD_PARAMS(HYD_ENUM_) N_P };
#define HYD_ROW_(id, name, unit, start, desc) {name, PYCTRL_PARAMETER, id, unit, start, desc},

enum {
    X_E_HEAT = BLD_NX,
    X_T_GEN,
    X_SUP,                 /* NP supply volumes */
    X_RET = X_SUP + NP,    /* NP return volumes */
    X_RAD = X_RET + NP,    /* NR segments of radiator 1, then 2, then 3 */
    N_X = X_RAD + BLD_ZONES * NR
};
enum { U_Y1, U_Y2, U_Y3, N_U };
enum { O_Q_RAD1 = BLD_NO, O_Q_RAD2, O_Q_RAD3, O_Q_GEN, O_T_GEN, O_T_SUPPLY, O_T_RETURN, O_M_FLOW, O_E_HEAT, O_U,
       N_O };

#define RAD_ROWS_(z)                                                                                          \
    {"rad" #z ".T[1]", PYCTRL_STATE, X_RAD + ((z) - 1) * NR, "degC", 40.0, "Radiator zone " #z ", segment 1 (inlet)"}, \
    {"rad" #z ".T[2]", PYCTRL_STATE, X_RAD + ((z) - 1) * NR + 1, "degC", 40.0, "Radiator zone " #z ", segment 2"},     \
    {"rad" #z ".T[3]", PYCTRL_STATE, X_RAD + ((z) - 1) * NR + 2, "degC", 40.0, "Radiator zone " #z ", segment 3 (outlet)"},

/* Ranges beyond the defaults by unit of csrc/sim/ranges.c (quantities
 * that must be > 0 or >= 0, temperatures within -100..200 degC). */
#define HYD_BLD_RANGE_ROWS                                                                                        \
    {"g_win", 0.0, 1.0, 0}, {"alpha_wall", 0.0, 1.0, 0}, {"alpha_roof", 0.0, 1.0, 0}, {"albedo", 0.0, 1.0, 0}, \
    {"weather_clearness", 0.0, 1.0, 0}, {"weather_T_year_amp", 0.0, 50.0, 0},                              \
    {"weather_T_day_amp", 0.0, 50.0, 0}, {"weather_latitude", -90.0, 90.0, 0},                             \
    {"weather_longitude", -180.0, 180.0, 0}, {"weather_time_zone", -12.0, 14.0, 0},                        \
    {"zone_width", 0.0, 1000.0, 1}, {"zone_depth", 0.0, 1000.0, 1}, {"zone_height", 0.0, 100.0, 1}

/* Valve commands: 0 (closed) .. 1 (open); clamp01() saturates others. */
static const pyctrl_model_range hydronic_ranges[] = {
    HYD_BLD_RANGE_ROWS,
    {"dT_gen", 0.0, 100.0, 1}, {"dT_nom", 0.0, 200.0, 1}, {"n_rad", 1.0, 2.0, 0},
    {"y1", 0.0, 1.0, 0}, {"y2", 0.0, 1.0, 0}, {"y3", 0.0, 1.0, 0},
};

static const pyctrl_model_var hydronic_vars[] = {
    BLD_PARAM_ROWS
    HYD_PARAMS(HYD_ROW_)
    BLD_STATE_ROWS
    {"E_heat", PYCTRL_STATE, X_E_HEAT, "kWh", 0.0, "Heat produced by the generator since the start"},
    {"T_gen", PYCTRL_STATE, X_T_GEN, "degC", 40.0, "Generator water temperature (leaves to the supply main)"},
    {"supply.T[1]", PYCTRL_STATE, X_SUP, "degC", 40.0, "Supply main, volume 1"},
    {"supply.T[2]", PYCTRL_STATE, X_SUP + 1, "degC", 40.0, "Supply main, volume 2 (to the radiators)"},
    {"return.T[1]", PYCTRL_STATE, X_RET, "degC", 40.0, "Return main, volume 1 (from the radiators)"},
    {"return.T[2]", PYCTRL_STATE, X_RET + 1, "degC", 40.0, "Return main, volume 2 (to the generator)"},
    RAD_ROWS_(1)
    RAD_ROWS_(2)
    RAD_ROWS_(3)
    {"y1", PYCTRL_INPUT, U_Y1, "1", 0.0, "Radiator valve zone 1 (0 closed .. 1 open, held between samples)"},
    {"y2", PYCTRL_INPUT, U_Y2, "1", 0.0, "Radiator valve zone 2 (0 closed .. 1 open, held between samples)"},
    {"y3", PYCTRL_INPUT, U_Y3, "1", 0.0, "Radiator valve zone 3 (0 closed .. 1 open, held between samples)"},
    BLD_OUTPUT_ROWS
    {"Q1", PYCTRL_OUTPUT, O_Q_RAD1, "W", 0.0, "Heat from radiator 1 to zone 1"},
    {"Q2", PYCTRL_OUTPUT, O_Q_RAD2, "W", 0.0, "Heat from radiator 2 to zone 2"},
    {"Q3", PYCTRL_OUTPUT, O_Q_RAD3, "W", 0.0, "Heat from radiator 3 to zone 3"},
    {"Q_gen", PYCTRL_OUTPUT, O_Q_GEN, "W", 0.0, "Heat output of the generator"},
    {"T_gen", PYCTRL_OUTPUT, O_T_GEN, "degC", 0.0, "Generator water temperature"},
    {"T_supply", PYCTRL_OUTPUT, O_T_SUPPLY, "degC", 0.0, "Supply temperature at the radiators"},
    {"T_return", PYCTRL_OUTPUT, O_T_RETURN, "degC", 0.0, "Return temperature at the generator"},
    {"m_flow", PYCTRL_OUTPUT, O_M_FLOW, "kg/s", 0.0, "Water flow through the generator"},
    {"E_heat", PYCTRL_OUTPUT, O_E_HEAT, "kWh", 0.0, "Heat produced by the generator since the start"},
    {"U", PYCTRL_OUTPUT, O_U, "kWh", 0.0, "Heat stored in the model, sum of C*T (relative to 0 degC)"},
};

static const int hydronic_measurements[] = {O_T1, O_T2, O_T3};
static const int hydronic_commands[] = {U_Y1, U_Y2, U_Y3};
static const char *const hydronic_strings[] = {BLD_STRING_PARAM};
static const char *const hydronic_string_descriptions[] = {BLD_STRING_PARAM_DESCRIPTION};
static const int air_index[BLD_ZONES] = {BLD_X_AIR1, BLD_X_AIR2, BLD_X_AIR3};

static double clamp01(double v)
{
    return v < 0.0 ? 0.0 : (v > 1.0 ? 1.0 : v);
}

/* Everything the hydronic part exchanges, from (p, x, u). */
typedef struct flows {
    double m_z[BLD_ZONES], m;  /* kg/s */
    double q_seg[BLD_ZONES][NR]; /* W, radiator segment to zone air */
    double q_rad[BLD_ZONES];   /* W */
    double q_gen;              /* W */
    double T_mix;              /* degC, return manifold */
} flows;

static void hydronic_flows(const double *p, const double *x, const double *u, flows *f)
{
    int z, j;
    f->m = 0.0;
    for (z = 0; z < BLD_ZONES; z++) {
        f->m_z[z] = clamp01(u[U_Y1 + z]) * p[P_M_NOM];
        f->m += f->m_z[z];
        f->q_rad[z] = 0.0;
        for (j = 0; j < NR; j++) {
            const double dT = x[X_RAD + z * NR + j] - x[air_index[z]];
            const double q = p[P_Q_RAD_NOM] / NR * pow(fabs(dT) / p[P_DT_NOM], p[P_N_RAD]);
            f->q_seg[z][j] = dT >= 0.0 ? q : -q;
            f->q_rad[z] += f->q_seg[z][j];
        }
    }
    if (f->m > 0.0) {
        f->T_mix = 0.0;
        for (z = 0; z < BLD_ZONES; z++) {
            f->T_mix += f->m_z[z] * x[X_RAD + z * NR + NR - 1];
        }
        f->T_mix /= f->m;
    } else {
        f->T_mix = x[X_RET]; /* no flow: the value does not matter, keep it finite */
    }
    f->q_gen = p[P_Q_GEN_MAX] * clamp01((p[P_T_SUP_SET] - x[X_T_GEN]) / p[P_DT_GEN]);
}

static int hydronic_setup(const double *p, const char *const *strings, void **data, char *err, int err_cap)
{
    static const int positive[] = {P_DT_GEN, P_C_GEN, P_C_PIPE, P_CP_W, P_M_NOM, P_Q_RAD_NOM, P_DT_NOM, P_N_RAD,
                                   P_C_RAD};
    static const char *const names[] = {"dT_gen", "C_gen", "C_pipe", "cp_w", "m_nom", "Q_rad_nom", "dT_nom",
                                        "n_rad", "C_rad"};
    bld_data *d = NULL;
    size_t i;
    int rc;
    for (i = 0; i < sizeof positive / sizeof positive[0]; i++) {
        if (!(p[positive[i]] > 0.0)) {
            snprintf(err, (size_t)err_cap, "parameter %s must be > 0, got %g", names[i], p[positive[i]]);
            *data = NULL;
            return -1;
        }
    }
    rc = bld_setup(p, strings[0], &d, err, err_cap);
    *data = d;
    return rc;
}

static void hydronic_teardown(void *data)
{
    bld_teardown(data);
}

static int hydronic_initial_state(const void *data, const double *p, double t0, double *x0)
{
    int i;
    bld_initial_state(data, p, t0, x0);
    x0[X_E_HEAT] = 0.0;
    for (i = X_T_GEN; i < N_X; i++) {
        x0[i] = p[P_T_WATER_START];
    }
    return 0;
}

static int hydronic_derivatives(const void *data, const double *p, double t, const double *x, const double *u,
                                double *dx)
{
    const double cp = p[P_CP_W], Tp = p[P_T_PLANT];
    const double C_vol = p[P_C_PIPE] / NP, UA_vol = p[P_UA_PIPE] / NP, C_seg = p[P_C_RAD] / NR;
    double loss, T_in;
    flows f;
    int i, z, j;

    hydronic_flows(p, x, u, &f);
    bld_derivatives(data, p, t, x, f.q_rad, dx);

    loss = p[P_UA_GEN] * (x[X_T_GEN] - Tp);
    dx[X_T_GEN] = (f.q_gen + f.m * cp * (x[X_RET + NP - 1] - x[X_T_GEN]) - p[P_UA_GEN] * (x[X_T_GEN] - Tp)) /
                  p[P_C_GEN];
    T_in = x[X_T_GEN];
    for (i = 0; i < NP; i++) {
        const double T = x[X_SUP + i];
        dx[X_SUP + i] = (f.m * cp * (T_in - T) - UA_vol * (T - Tp)) / C_vol;
        loss += UA_vol * (T - Tp);
        T_in = T;
    }
    for (z = 0; z < BLD_ZONES; z++) {
        T_in = x[X_SUP + NP - 1];
        for (j = 0; j < NR; j++) {
            const double T = x[X_RAD + z * NR + j];
            dx[X_RAD + z * NR + j] = (f.m_z[z] * cp * (T_in - T) - f.q_seg[z][j]) / C_seg;
            T_in = T;
        }
    }
    T_in = f.T_mix;
    for (i = 0; i < NP; i++) {
        const double T = x[X_RET + i];
        dx[X_RET + i] = (f.m * cp * (T_in - T) - UA_vol * (T - Tp)) / C_vol;
        loss += UA_vol * (T - Tp);
        T_in = T;
    }
    dx[BLD_X_E_OUT] += loss / 3.6e6;
    dx[X_E_HEAT] = f.q_gen / 3.6e6;
    return 0;
}

/* Heat stored in the water side (kWh relative to 0 degC). */
static double water_energy(const double *p, const double *x)
{
    double u = p[P_C_GEN] * x[X_T_GEN];
    int i;
    for (i = 0; i < NP; i++) {
        u += p[P_C_PIPE] / NP * (x[X_SUP + i] + x[X_RET + i]);
    }
    for (i = 0; i < BLD_ZONES * NR; i++) {
        u += p[P_C_RAD] / NR * x[X_RAD + i];
    }
    return u / 3.6e6;
}

static int hydronic_outputs(const void *data, const double *p, double t, const double *x, const double *u,
                            double *out)
{
    flows f;
    hydronic_flows(p, x, u, &f);
    bld_outputs(data, p, t, x, out);
    out[O_Q_RAD1] = f.q_rad[0];
    out[O_Q_RAD2] = f.q_rad[1];
    out[O_Q_RAD3] = f.q_rad[2];
    out[O_Q_GEN] = f.q_gen;
    out[O_T_GEN] = x[X_T_GEN];
    out[O_T_SUPPLY] = x[X_SUP + NP - 1];
    out[O_T_RETURN] = x[X_RET + NP - 1];
    out[O_M_FLOW] = f.m;
    out[O_E_HEAT] = x[X_E_HEAT];
    out[O_U] = out[O_U_BLD] + water_energy(p, x);
    return 0;
}

const pyctrl_model pyctrl_model_hydronic = {
    "hydronic",
    "Three-zone building of model building with a hydronic system: modulating generator, supply and return "
    "mains, a radiator (EN 442) and valve per zone",
    N_P, N_X, N_U, N_O,
    hydronic_vars, (int)(sizeof hydronic_vars / sizeof hydronic_vars[0]),
    hydronic_measurements, 3,
    hydronic_commands, 3,
    hydronic_strings, hydronic_string_descriptions, 1,
    hydronic_setup, hydronic_teardown,
    hydronic_initial_state,
    hydronic_derivatives,
    hydronic_outputs,
    0.0, NULL, /* no discrete part */
    /* Dense: the radiators couple the zone airs (far apart in the building
     * block) with the water states at the end. */
    0,
    hydronic_ranges, (int)(sizeof hydronic_ranges / sizeof hydronic_ranges[0]),
    0, 0, NULL, /* no independent blocks: CVODE over all states */
};
