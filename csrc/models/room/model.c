/*
 * room/model.c - the HysteresisRoom plant: a two-state single-zone room
 * (air + wall mass) heated by an on/off heater, outdoor temperature a daily
 * sine.  Must stay identical to PyCtrl.Examples.HysteresisRoom in Modelica.
 *
 *   C_a*der(T_a) = (T_w - T_a)/R_aw + (T_out - T_a)/R_ao + Q_h*y
 *   (y saturated to 0..1; the Modelica example only ever gives 0 or 1)
 *   C_w*der(T_w) = (T_a - T_w)/R_aw + (T_out - T_w)/R_wo
 *   T_out = T_out_mean + T_out_amp*sin(2*pi*(t - t_shift)/86400)
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
#include "pyctrl_model.h"

#include <math.h>
#include <stddef.h>

/* Indices into p[]; the order is the order of the variable table. */
enum { P_C_A, P_C_W, P_R_AW, P_R_AO, P_R_WO, P_Q_H, P_T_OUT_MEAN, P_T_OUT_AMP, P_T_SHIFT,
       P_T_A_START, P_T_W_START, N_P };
enum { X_T_A, X_T_W, N_X };
enum { U_Y, N_U };
enum { O_T_A, O_T_W, O_T_OUT, O_Q, N_O };

#define SECONDS_PER_DAY 86400.0
#define TWO_PI 6.283185307179586476925286766559

static const pyctrl_model_var room_vars[] = {
    {"C_a", PYCTRL_PARAMETER, P_C_A, "J/K", 2.0e6, "Heat capacity of air and furniture"},
    {"C_w", PYCTRL_PARAMETER, P_C_W, "J/K", 2.0e7, "Heat capacity of the wall mass"},
    {"R_aw", PYCTRL_PARAMETER, P_R_AW, "K/W", 0.002, "Thermal resistance air-wall"},
    {"R_ao", PYCTRL_PARAMETER, P_R_AO, "K/W", 0.02, "Thermal resistance air-outdoor (ventilation and windows)"},
    {"R_wo", PYCTRL_PARAMETER, P_R_WO, "K/W", 0.01, "Thermal resistance wall-outdoor"},
    {"Q_h", PYCTRL_PARAMETER, P_Q_H, "W", 3000.0, "Heater power"},
    {"T_out_mean", PYCTRL_PARAMETER, P_T_OUT_MEAN, "degC", 5.0, "Mean outdoor temperature"},
    {"T_out_amp", PYCTRL_PARAMETER, P_T_OUT_AMP, "K", 5.0, "Amplitude of the daily outdoor temperature swing"},
    {"t_shift", PYCTRL_PARAMETER, P_T_SHIFT, "s", 32400.0, "Phase shift of the outdoor sine (peak at 15:00)"},
    {"T_a_start", PYCTRL_PARAMETER, P_T_A_START, "degC", 18.0, "Initial zone air temperature"},
    {"T_w_start", PYCTRL_PARAMETER, P_T_W_START, "degC", 18.0, "Initial wall temperature"},
    {"T_a", PYCTRL_STATE, X_T_A, "degC", 18.0, "Zone air temperature"},
    {"T_w", PYCTRL_STATE, X_T_W, "degC", 18.0, "Wall temperature"},
    {"y", PYCTRL_INPUT, U_Y, "1", 0.0, "Heater command (0 or 1), held between samples"},
    {"T_a", PYCTRL_OUTPUT, O_T_A, "degC", 0.0, "Zone air temperature (the controller's measurement)"},
    {"T_w", PYCTRL_OUTPUT, O_T_W, "degC", 0.0, "Wall temperature"},
    {"T_out", PYCTRL_OUTPUT, O_T_OUT, "degC", 0.0, "Outdoor temperature"},
    {"Q", PYCTRL_OUTPUT, O_Q, "W", 0.0, "Heat delivered by the heater, Q_h*y"},
};

/* The heater command is 0 (off) .. 1 (Q_h); others are saturated (heater_fraction). */
static const pyctrl_model_range room_ranges[] = {
    {"T_out_amp", 0.0, 100.0, 0},
    {"t_shift", -1e9, 1e9, 0},
    {"y", 0.0, 1.0, 0},
};

static const int room_measurements[] = {O_T_A};
static const int room_commands[] = {U_Y};

static double outdoor_temperature(const double *p, double t)
{
    return p[P_T_OUT_MEAN] + p[P_T_OUT_AMP] * sin(TWO_PI * (t - p[P_T_SHIFT]) / SECONDS_PER_DAY);
}

/* The heater gives 0 .. Q_h: a command outside 0..1 saturates, as the
 * building models' heaters do (the harness reports it). */
static double heater_fraction(const double *u)
{
    return u[U_Y] < 0.0 ? 0.0 : (u[U_Y] > 1.0 ? 1.0 : u[U_Y]);
}

static int room_initial_state(const void *data, const double *p, double t0, double *x0)
{
    (void)data;
    (void)t0;
    x0[X_T_A] = p[P_T_A_START];
    x0[X_T_W] = p[P_T_W_START];
    return 0;
}

static int room_derivatives(const void *data, const double *p, double t, const double *x, const double *u, double *dx)
{
    (void)data;
    const double T_a = x[X_T_A];
    const double T_w = x[X_T_W];
    const double T_out = outdoor_temperature(p, t);
    dx[X_T_A] = ((T_w - T_a) / p[P_R_AW] + (T_out - T_a) / p[P_R_AO] + p[P_Q_H] * heater_fraction(u)) / p[P_C_A];
    dx[X_T_W] = ((T_a - T_w) / p[P_R_AW] + (T_out - T_w) / p[P_R_WO]) / p[P_C_W];
    return 0;
}

static int room_outputs(const void *data, const double *p, double t, const double *x, const double *u, double *out)
{
    (void)data;
    out[O_T_A] = x[X_T_A];
    out[O_T_W] = x[X_T_W];
    out[O_T_OUT] = outdoor_temperature(p, t);
    out[O_Q] = p[P_Q_H] * heater_fraction(u);
    return 0;
}

const pyctrl_model pyctrl_model_room = {
    "room",
    "HysteresisRoom: two-state single-zone room (air, wall) with an on/off heater and a daily outdoor sine",
    N_P, N_X, N_U, N_O,
    room_vars, (int)(sizeof room_vars / sizeof room_vars[0]),
    room_measurements, 1,
    room_commands, 1,
    NULL, NULL, 0, /* no string parameters */
    NULL, NULL,    /* no setup: the room needs no data */
    room_initial_state,
    room_derivatives,
    room_outputs,
    0.0, NULL, /* no discrete part */
    0,         /* dense Jacobian (2 states) */
    room_ranges, (int)(sizeof room_ranges / sizeof room_ranges[0]),
    0, 0, NULL, /* no independent blocks: CVODE over all states */
};
