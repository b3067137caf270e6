/*
 * building/model.c - model "building": the detailed three-zone building of
 * building.h (150 thermal states) heated by one ideal heater per zone, the
 * first plant of the coupling benchmark (issue #4).
 *
 *   Q_z = clamp(y_z, 0, 1) * Q_nom        heat into zone z's air, W
 *   der(E_heat) = (Q_1 + Q_2 + Q_3) / 3.6e6   kWh, for the energy balance
 *   everything else: building.h / building.c
 *
 * Measurements: T1, T2, T3 (zone air).  Commands: y1, y2, y3.
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
#include "building.h"

#include <stddef.h>

enum { X_E_HEAT = BLD_NX, N_X };
enum { U_Y1, U_Y2, U_Y3, N_U };
enum { O_Q1 = BLD_NO, O_Q2, O_Q3, O_E_HEAT, O_U, N_O };

/* Ranges beyond the defaults by unit of csrc/sim/ranges.c (quantities
 * that must be > 0 or >= 0, temperatures within -100..200 degC). */
#define BLD_RANGE_ROWS                                                                                        \
    {"g_win", 0.0, 1.0, 0}, {"alpha_wall", 0.0, 1.0, 0}, {"alpha_roof", 0.0, 1.0, 0}, {"albedo", 0.0, 1.0, 0}, \
    {"weather_clearness", 0.0, 1.0, 0}, {"weather_T_year_amp", 0.0, 50.0, 0},                              \
    {"weather_T_day_amp", 0.0, 50.0, 0}, {"weather_latitude", -90.0, 90.0, 0},                             \
    {"weather_longitude", -180.0, 180.0, 0}, {"weather_time_zone", -12.0, 14.0, 0},                        \
    {"zone_width", 0.0, 1000.0, 1}, {"zone_depth", 0.0, 1000.0, 1}, {"zone_height", 0.0, 100.0, 1}

/* Heater commands: 0 (off) .. 1 (Q_nom); heater_power() saturates others. */
static const pyctrl_model_range building_ranges[] = {
    BLD_RANGE_ROWS,
    {"y1", 0.0, 1.0, 0}, {"y2", 0.0, 1.0, 0}, {"y3", 0.0, 1.0, 0},
};

static const pyctrl_model_var building_vars[] = {
    BLD_PARAM_ROWS
    BLD_STATE_ROWS
    {"E_heat", PYCTRL_STATE, X_E_HEAT, "kWh", 0.0, "Heat delivered by the three heaters since the start"},
    {"y1", PYCTRL_INPUT, U_Y1, "1", 0.0, "Heater command zone 1 (0..1, held between samples)"},
    {"y2", PYCTRL_INPUT, U_Y2, "1", 0.0, "Heater command zone 2 (0..1, held between samples)"},
    {"y3", PYCTRL_INPUT, U_Y3, "1", 0.0, "Heater command zone 3 (0..1, held between samples)"},
    BLD_OUTPUT_ROWS
    {"Q1", PYCTRL_OUTPUT, O_Q1, "W", 0.0, "Heat delivered to zone 1"},
    {"Q2", PYCTRL_OUTPUT, O_Q2, "W", 0.0, "Heat delivered to zone 2"},
    {"Q3", PYCTRL_OUTPUT, O_Q3, "W", 0.0, "Heat delivered to zone 3"},
    {"E_heat", PYCTRL_OUTPUT, O_E_HEAT, "kWh", 0.0, "Heat delivered since the start"},
    {"U", PYCTRL_OUTPUT, O_U, "kWh", 0.0, "Heat stored in the model, sum of C*T (relative to 0 degC)"},
};

static const int building_measurements[] = {O_T1, O_T2, O_T3};
static const int building_commands[] = {U_Y1, U_Y2, U_Y3};
static const char *const building_strings[] = {BLD_STRING_PARAM};
static const char *const building_string_descriptions[] = {BLD_STRING_PARAM_DESCRIPTION};

static void heater_power(const double *p, const double *u, double *q)
{
    int z;
    for (z = 0; z < BLD_ZONES; z++) {
        /* A heater cannot give more than its rating, nor cool. */
        const double y = u[U_Y1 + z] < 0.0 ? 0.0 : (u[U_Y1 + z] > 1.0 ? 1.0 : u[U_Y1 + z]);
        q[z] = y * p[P_Q_NOM];
    }
}

static int building_setup(const double *p, const char *const *strings, void **data, char *err, int err_cap)
{
    bld_data *d = NULL;
    int rc = bld_setup(p, strings[0], &d, err, err_cap);
    *data = d;
    return rc;
}

static void building_teardown(void *data)
{
    bld_teardown(data);
}

static int building_initial_state(const void *data, const double *p, double t0, double *x0)
{
    bld_initial_state(data, p, t0, x0);
    x0[X_E_HEAT] = 0.0;
    return 0;
}

static int building_derivatives(const void *data, const double *p, double t, const double *x, const double *u,
                                double *dx)
{
    double q[BLD_ZONES];
    heater_power(p, u, q);
    bld_derivatives(data, p, t, x, q, dx);
    dx[X_E_HEAT] = (q[0] + q[1] + q[2]) / 3.6e6;
    return 0;
}

static int building_outputs(const void *data, const double *p, double t, const double *x, const double *u,
                            double *out)
{
    double q[BLD_ZONES];
    heater_power(p, u, q);
    bld_outputs(data, p, t, x, out);
    out[O_Q1] = q[0];
    out[O_Q2] = q[1];
    out[O_Q3] = q[2];
    out[O_E_HEAT] = x[X_E_HEAT];
    out[O_U] = out[O_U_BLD];
    return 0;
}

const pyctrl_model pyctrl_model_building = {
    "building",
    "Three-zone building (windows, multi-layer walls, floor on ground, roof in finite volumes; 150 thermal "
    "states), an ideal heater per zone, weather from a file or the analytic default",
    BLD_NP, N_X, N_U, N_O,
    building_vars, (int)(sizeof building_vars / sizeof building_vars[0]),
    building_measurements, 3,
    building_commands, 3,
    building_strings, building_string_descriptions, 1,
    building_setup, building_teardown,
    building_initial_state,
    building_derivatives,
    building_outputs,
    0.0, NULL, /* no discrete part */
    /* The E_* accumulators (last states) are read by nothing, so their
     * rows may fall outside the band: Newton converges on the thermal
     * states and the accumulators follow in the same iteration. */
    BLD_HALF_BANDWIDTH,
    building_ranges, (int)(sizeof building_ranges / sizeof building_ranges[0]),
    0, 0, NULL, /* no independent blocks: CVODE over all states */
};
