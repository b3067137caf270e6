/*
 * nbh.h - what the parts of the neighbourhood plant share: sizes, the
 * state/parameter/output layout, the scenario data and the discrete state
 * kept between the model's 60 s instants.  Not installed.
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
#ifndef PYCTRL_NBH_H
#define PYCTRL_NBH_H

#include "feeder.h"
#include <stdint.h>
#include <stdio.h>

#define NBH_N 33            /* dwellings, at feeder nodes 2..34 */
#define NBH_LAYERS 10       /* DHW tank layers, 1 = top */
#define NBH_SENSOR_BOTTOM 8 /* layer of the "bottom" tank sensor */
#define NBH_STEP 60.0       /* s: profile step = discrete period of the model */

#define NBH_CP_WATER 4180.0  /* J/(kg K) */
#define NBH_RHO_WATER 1000.0 /* kg/m3; the taps' l/min are converted with it */
#define NBH_J_PER_KWH 3.6e6

/* ---- parameters (one set for all dwellings) ---- */
enum {
    /* dwelling */
    P_C_AIR, P_C_MASS, P_C_SLAB, P_G_AM, P_G_AS, P_UA_AIR, P_UA_MASS, P_A_SOL, P_F_SOL_AIR, P_F_INT_AIR,
    P_FH_BAND, P_T_AIR_START, P_T_MASS_START, P_T_SLAB_START,
    /* tank */
    P_V_TANK, P_H_TANK, P_UA_TANK, P_K_WATER, P_K_MIX, P_T_COLD, P_T_MIX, P_HX_FIRST, P_T_TANK_START,
    /* heat pump */
    P_Q_NOM, P_M_HP, P_UA_HX, P_UA_FH, P_T_COND_MIN, P_T_COND_MAX, P_MOD_MIN, P_MOD_RESTART,
    /* PV and grid */
    P_V_SOURCE, P_V_TRIP, P_T_OFF,
    NBH_NP
};

/* ---- states: dwelling-major, NBH_NXD per dwelling, then the globals ----
 * Inside a dwelling every strong coupling is between neighbours: mass -
 * air - slab, and the tank layers (conduction, buoyancy, the draw-off's
 * plug flow with the valve's hot fraction held over the minute).  So the
 * Newton matrix is taken tridiagonal (NBH_HALF_BANDWIDTH 1).  What that
 * leaves out is weak: the tank's loss into the zone air (0.16 W/K per
 * layer against the air's 2500 W/K and a layer's 125 kJ/K) and the rows of
 * the energy integrals, which no state reads.  The Newton matrix only
 * steers the corrector; CVODE's error control, hence the accuracy, uses
 * the full right-hand side. */
enum {
    XD_T_MASS,
    XD_T_AIR,
    XD_T_SLAB,
    XD_T_TANK,      /* layers 1..10 at XD_T_TANK + 0..9 */
    XD_DEFICIT = XD_T_TANK + NBH_LAYERS, /* K h below the set-point */
    XD_E_ZONE_LOSS, /* kWh, zone heat loss to outdoors */
    XD_E_TANK_LOSS, /* kWh, tank heat loss into the zone */
    XD_E_DRAW,      /* kWh, heat drawn at the taps (above cold water) */
    NBH_NXD
};
/* Global integrals whose rates do not depend on any state (piecewise
 * constant between the model's instants and the controller's samples), so
 * they add nothing to the Jacobian. */
enum { XG_E_HP, XG_E_TANK_HEAT, XG_E_FH_HEAT, XG_E_LOSS, XG_E_IMPORT, XG_E_EXPORT, NBH_NXG };
#define NBH_XG0 (NBH_N * NBH_NXD)
#define NBH_NX (NBH_XG0 + NBH_NXG)
#define NBH_HALF_BANDWIDTH 1
#define XI(k, s) ((k) * NBH_NXD + (s))

/* ---- outputs: the controller's measurements first, in the interface's order ---- */
enum {
    O_TIME, O_T_OUT,
    O_T_TOP, O_T_BOTTOM = O_T_TOP + NBH_N, O_V = O_T_BOTTOM + NBH_N, O_P_PV = O_V + NBH_N,
    O_PV_ON = O_P_PV + NBH_N, O_P_LOAD = O_PV_ON + NBH_N, O_P_HP = O_P_LOAD + NBH_N,
    O_DHW_CMD = O_P_HP + NBH_N,
    NBH_N_MEASUREMENTS = O_DHW_CMD + NBH_N,
    /* per dwelling, not measured */
    O_COP = NBH_N_MEASUREMENTS, O_Q_HP = O_COP + NBH_N, O_T_COND = O_Q_HP + NBH_N,
    /* metrics of the whole neighbourhood */
    O_HP_KWH = O_T_COND + NBH_N, O_HOUSEHOLD_KWH, O_CONSUMPTION_KWH, O_PV_PRODUCED_KWH, O_PV_CURTAILED_KWH,
    O_OHMIC_LOSS_KWH, O_IMPORT_KWH, O_EXPORT_KWH, O_SELF_CONSUMPTION, O_DHW_COLD_DRAWS, O_ZONE_DEFICIT_KH,
    O_MAX_VOLTAGE_V, O_INVERTER_TRIPS, O_TANK_HEAT_KWH, O_DRAW_KWH, O_TANK_LOSS_KWH, O_TANK_ENERGY_KWH,
    O_FH_HEAT_KWH, O_ZONE_GAIN_KWH, O_ZONE_LOSS_KWH, O_ZONE_ENERGY_KWH, O_P_LOSS, O_P_HEAD, O_V_MAX_NOW,
    /* sums over the dwellings, so that a long run can keep these instead of 33 columns each */
    O_V_MIN_NOW, O_P_PV_SUM, O_P_USE_SUM, O_SLAB_ENERGY_KWH,
    /* DHW the taps asked for at T_mix and did not get (python/pyctrl/neighborhood/metrics.py,
     * dhw_unmet_kwh), so that a long run needs no profiles for it */
    O_DHW_UNMET_KWH,
    NBH_NO
};

/* ---- the scenario directory (scenario.c) ---- */

/* profiles.csv columns */
enum { C_TIME, C_T_OUT, C_I_SOL, C_PV, C_LOAD = C_PV + NBH_N, C_DHW = C_LOAD + NBH_N,
       C_T_SET = C_DHW + NBH_N, C_Q_INT = C_T_SET + NBH_N, NBH_NCOLS = C_Q_INT + NBH_N };

/* Rows of profiles.bin held in memory at once: one day of 60 s steps. */
#define NBH_BLOCK_ROWS 1440

typedef struct nbh_scenario {
    double start, stop, step;
    long n_rows;
    double *rows;        /* rows [first, first + count) of the profiles, row-major */
    long first, count, cap;
    FILE *bin;           /* profiles.bin, read a block at a time; NULL: profiles.csv, all in memory */
    uint64_t data_offset;
    char path[4096];     /* the profiles file, for messages */
} nbh_scenario;

/* Open DIR/scenario.json and DIR/profiles.bin (else DIR/profiles.csv),
 * checking every row; 0 or -1 with err set. */
int nbh_scenario_read(const char *dir, nbh_scenario *sc, char *err, int err_cap);
/* Profile row j (0 = start), reading its block if it is not in memory;
 * NULL with err set if it cannot be read. */
const double *nbh_scenario_row(nbh_scenario *sc, long j, char *err, int err_cap);
void nbh_scenario_free(nbh_scenario *sc);
/* The expected name of profiles.csv column c into buf. */
void nbh_column_name(int c, char *buf, int cap);

/* ---- what holds between two instants (set by update, read by the equations) ---- */

/* Heat pump operating point of one dwelling in each of its two modes,
 * fixed at an instant (the unit's controller sets compressor speed once
 * per minute); which mode applies follows the DHW command at once. */
typedef struct nbh_hp {
    double q_dhw, p_dhw, cop_dhw, t_cond_dhw; /* charging the tank (q = 0: tank at its limit) */
    double q_fh, p_fh, cop_fh, t_cond_fh;     /* serving the floor heating (q = 0: no demand) */
} nbh_hp;

/* Everything the derivatives read that only changes at instants: compared
 * before/after an update to tell the harness whether to restart CVODE.
 * Only doubles, so memcmp sees no padding. */
typedef struct nbh_held {
    double t_out, i_sol;
    double p_pv_avail[NBH_N], p_load[NBH_N], dhw_lpm[NBH_N], t_set[NBH_N], q_int[NBH_N];
    double hot_fraction[NBH_N]; /* mixing valve, set from the top temperature at the instant */
    double pv_on[NBH_N];
    nbh_hp hp[NBH_N];
} nbh_held;

/* The latest feeder solution, for the injections of the held values and
 * one pattern of DHW commands.  Mutable behind the const data the
 * equations get: it is a memo (the same inputs give the same solution),
 * computed when the commands or the held values change. */
typedef struct nbh_grid {
    unsigned long key;           /* nbh_data.generation it was solved for */
    unsigned char mode[NBH_N];   /* and the DHW commands */
    int valid;
    feeder_solution sol;
    double v_max_seen;           /* over every operating point solved */
    int failed;
    char err[256];
} nbh_grid;

typedef struct nbh_data {
    nbh_scenario sc;
    nbh_held held;
    unsigned long generation;    /* bumped whenever held changes */
    long row;                    /* profile row in force */
    int started;
    double t_last;               /* last instant */
    double pv_off_until[NBH_N];
    unsigned char fh_running[NBH_N];
    unsigned char draw_active[NBH_N], draw_cold[NBH_N];
    double trips, cold_draws;
    /* profile-only integrals (J), exact: their rates change only at instants */
    double e_pv, e_curt, e_load, e_gain;
    /* DHW shortfall at T_mix: the rate (W) fixed at the last instant, and its integral (J) */
    double unmet_w, e_unmet;
    nbh_grid *grid;
} nbh_data;

/* ---- the parts ---- */

/* zone.c: der of dwelling k's zone states, deficit and zone-loss integral. */
void nbh_zone_derivatives(const double *p, double t_out, double q_sol, double q_int, double t_set, double q_fh,
                          double q_tank_loss, const double *xd, double *dxd);
/* Fraction 0..1 of the heat pump's nominal output the floor heating asks for. */
double nbh_fh_demand(const double *p, double t_air, double t_set);

/* tank.c: der of one tank's layers, E_tank_loss and E_draw; *q_loss = its loss into the zone, W. */
void nbh_tank_derivatives(const double *p, double dhw_lpm, double hot_fraction, double q_hx, const double *xd,
                          double *dxd, double *q_loss);
/* Hot-water fraction of the mixing valve for a top temperature. */
double nbh_tank_hot_fraction(const double *p, double t_top);
/* Heat stored above cold water, J. */
double nbh_tank_energy(const double *p, const double *xd);

/* heatpump.c: COP at full load for the condenser's leaving water t_cond and
 * the outdoor air t_out (degC); the map is fixed by the reference's figures. */
double nbh_cop(double t_cond, double t_out);
void nbh_hp_operating_point(const double *p, const double *xd, double t_out, double fh_fraction, nbh_hp *hp);

/* inverter.c: trip logic at an instant; returns the number of new trips. */
int nbh_inverters_check(const double *p, double t, const double *v_nodes, const double *p_avail, double *pv_on,
                        double *off_until);
void nbh_inverters_reconnect(double t, double *pv_on, const double *off_until);

#endif /* PYCTRL_NBH_H */
