/*
 * neighborhood/model.c - the neighbourhood plant of the case study: 33
 * dwellings (zone + floor heating, DHW tank, heat pump, PV) at nodes 2..34
 * of the IEEE 34-node LV feeder, driven by a scenario directory.
 *
 * Parts (one file each): zone.c (3-state zone, thermostat), tank.c (10
 * layer stratified tank, mixing valve), heatpump.c (performance map,
 * operating point), inverter.c (overvoltage protection), feeder.c (the
 * backward-forward sweep), scenario.c (scenario.json + profiles.csv).
 *
 * Time: continuous for the heat flows; everything electric is held between
 * the model's instants (every 60 s, the profile step) and the
 * controller's samples (the DHW commands):
 *   at an instant  the profile row advances; the heat pump fixes its
 *                  operating point in both modes (from the temperatures
 *                  then); the thermostat fixes the floor-heating demand;
 *                  inverters reconnect or trip (inverter.c).
 *   at a sample    the DHW command selects which operating point applies.
 * So every electric power is piecewise constant, and the feeder is solved
 * once per change (a memo, nbh_grid) rather than per right-hand side.
 *
 * Energy metrics are exact: heat flows that depend on the states are
 * integrated as states (per dwelling, inside its band); electric and
 * heat-pump integrals are global states whose rates depend on no state;
 * PV, curtailment, household load and gains change only at instants and
 * are summed there (exactly, rate x interval).
 *
 * Outputs: the controller's measurements first, in the order of
 * python/pyctrl/neighborhood/interface.py (checked by a test), then per
 * dwelling COP, Q_hp, T_cond, then the neighbourhood's metrics.
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
#include "pyctrl_model.h"

#include "nbh.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define NBH_DWELLINGS(X)                                                                                    \
    X(1) X(2) X(3) X(4) X(5) X(6) X(7) X(8) X(9) X(10) X(11) X(12) X(13) X(14) X(15) X(16) X(17) X(18) X(19) \
    X(20) X(21) X(22) X(23) X(24) X(25) X(26) X(27) X(28) X(29) X(30) X(31) X(32) X(33)

#define PAR(i, name, unit, v, desc) {name, PYCTRL_PARAMETER, i, unit, v, desc},
#define DST(k, s, name, unit, v, desc) {name "[" #k "]", PYCTRL_STATE, XI((k) - 1, s), unit, v, desc},
#define LAYER(k, i) \
    {"tank[" #k "].T[" #i "]", PYCTRL_STATE, XI((k) - 1, XD_T_TANK + (i) - 1), "degC", 55.0, "DHW tank layer " #i " (1 = top)"},
#define DOUT(k, o, name, unit, desc) {name "[" #k "]", PYCTRL_OUTPUT, (o) + (k) - 1, unit, 0.0, desc},
#define GOUT(o, name, unit, desc) {name, PYCTRL_OUTPUT, o, unit, 0.0, desc},
#define GST(s, name, unit, desc) {name, PYCTRL_STATE, NBH_XG0 + (s), unit, 0.0, desc},

#define DWELLING_VARS(k)                                                                                       \
    DST(k, XD_T_MASS, "T_mass", "degC", 20.0, "Building mass temperature")                                     \
    DST(k, XD_T_AIR, "T_zone", "degC", 20.0, "Zone air temperature")                                           \
    DST(k, XD_T_SLAB, "T_slab", "degC", 22.0, "Floor-heating slab temperature")                                \
    LAYER(k, 1) LAYER(k, 2) LAYER(k, 3) LAYER(k, 4) LAYER(k, 5)                                              \
    LAYER(k, 6) LAYER(k, 7) LAYER(k, 8) LAYER(k, 9) LAYER(k, 10)                                             \
    DST(k, XD_DEFICIT, "zone_deficit", "K.h", 0.0, "Integral of max(T_set - T_zone, 0)")                      \
    DST(k, XD_E_ZONE_LOSS, "E_zone_loss", "kWh", 0.0, "Zone heat loss to outdoors since the start")           \
    DST(k, XD_E_TANK_LOSS, "E_tank_loss", "kWh", 0.0, "DHW tank heat loss into the zone since the start")     \
    DST(k, XD_E_DRAW, "E_draw", "kWh", 0.0, "Heat drawn at the taps (above cold water) since the start")      \
    DOUT(k, O_T_TOP, "T_top", "degC", "DHW tank temperature at the top sensor (layer 1 of 10)")               \
    DOUT(k, O_T_BOTTOM, "T_bottom", "degC", "DHW tank temperature at the bottom sensor (layer 8 of 10)")      \
    DOUT(k, O_V, "V", "V", "Voltage magnitude at the dwelling's feeder connection")                           \
    DOUT(k, O_P_PV, "P_pv", "W", "PV power injected by the inverter (0 while it is tripped)")                 \
    DOUT(k, O_PV_ON, "pv_on", "1", "1 while the PV inverter is connected, 0 while tripped")                   \
    DOUT(k, O_P_LOAD, "P_load", "W", "Household (appliance and lighting) electric power")                     \
    DOUT(k, O_P_HP, "P_hp", "W", "Heat pump electric power")                                                  \
    DOUT(k, O_DHW_CMD, "dhw_cmd", "1", "DHW command in force (1: heat pump charges the tank)")                \
    DOUT(k, O_COP, "COP", "1", "Heat pump COP at its operating point (0 while idle)")                         \
    DOUT(k, O_Q_HP, "Q_hp", "W", "Heat pump heat output (to the tank or the floor heating)")                  \
    DOUT(k, O_T_COND, "T_cond", "degC", "Water leaving the heat pump's condenser in the mode in force")               \
    {"dhw_cmd[" #k "]", PYCTRL_INPUT, (k) - 1, "1", 0.0,                                                       \
     "DHW command: >= 0.5 the heat pump charges the tank, else it serves the floor heating"},

static const pyctrl_model_var nbh_vars[] = {
    /* dwelling (the same for all 33) */
    PAR(P_C_AIR, "C_air", "J/K", 2.0e6, "Heat capacity of zone air and furniture")
    PAR(P_C_MASS, "C_mass", "J/K", 3.0e7, "Heat capacity of the massive walls and floors (about 230 kJ/K per m2 of 130 m2)")
    PAR(P_C_SLAB, "C_slab", "J/K", 1.2e7, "Heat capacity of the floor-heating screed (100 m2, 6 cm)")
    PAR(P_G_AM, "G_am", "W/K", 1500.0, "Conductance zone air - building mass (internal surfaces)")
    PAR(P_G_AS, "G_as", "W/K", 1000.0, "Conductance slab - zone air (about 10 W/m2K over 100 m2)")
    PAR(P_UA_AIR, "UA_air", "W/K", 61.0, "Loss coefficient air - outdoors: 26 m2 windows at 1.2, ventilation with heat recovery, infiltration (zone.c)")
    PAR(P_UA_MASS, "UA_mass", "W/K", 63.4, "Loss coefficient mass - outdoors: opaque walls, roof, floor on ground at U 0.24 (zone.c)")
    PAR(P_A_SOL, "A_sol", "m2", 3.0, "Effective solar aperture of the south windows (area x g x shading)")
    PAR(P_F_SOL_AIR, "f_sol_air", "1", 0.3, "Fraction of the solar gains on the air (rest on the mass)")
    PAR(P_F_INT_AIR, "f_int_air", "1", 0.5, "Convective fraction of the internal gains (rest on the mass)")
    PAR(P_FH_BAND, "FH_band", "K", 1.0, "Proportional band of the floor-heating thermostat, centred on T_set")
    PAR(P_T_AIR_START, "T_zone_start", "degC", 20.0, "Initial zone air temperature")
    PAR(P_T_MASS_START, "T_mass_start", "degC", 20.0, "Initial building mass temperature")
    PAR(P_T_SLAB_START, "T_slab_start", "degC", 22.0, "Initial slab temperature")
    /* tank */
    PAR(P_V_TANK, "V_tank", "m3", 0.3, "DHW tank volume")
    PAR(P_H_TANK, "H_tank", "m", 1.8, "DHW tank height")
    PAR(P_UA_TANK, "UA_tank", "W/K", 1.6, "DHW tank loss coefficient (U = 0.4 W/m2K + 0.5 W/K connections)")
    PAR(P_K_WATER, "k_water", "W/(m.K)", 0.6, "Thermal conductivity of water (conduction between layers)")
    PAR(P_K_MIX, "K_mix", "W/K", 24.0, "Buoyancy mixing coefficient: Q = K_mix n^1.5 max(T_below - T_above, 0)")
    PAR(P_T_COLD, "T_cold", "degC", 10.0, "Cold water temperature")
    PAR(P_T_MIX, "T_mix", "degC", 45.0, "Set temperature of the thermostatic mixing valve")
    PAR(P_HX_FIRST, "hx_first", "1", 6.0, "Top layer of the heat pump's heat exchanger (it spans hx_first..10)")
    PAR(P_T_TANK_START, "T_tank_start", "degC", 55.0, "Initial temperature of every tank layer")
    /* heat pump */
    PAR(P_Q_NOM, "Q_nom", "W", 2600.0, "Nominal heat output of the heat pump")
    PAR(P_M_HP, "m_hp", "kg/s", 0.125, "Water flow through the condenser (Q_nom over c_p x 5 K, the EN 14511 rating rise)")
    PAR(P_UA_HX, "UA_hx", "W/K", 2400.0, "Tank coil, water to tank (IDEAS StorageTank_OneIntHX: 4.1 m2, 1/(1/867 + 1/3300 + 1/4000) W/m2K)")
    PAR(P_UA_FH, "UA_fh", "W/K", 1600.0, "Floor-heating pipes, water to slab (100 m2 over 0.061 m2K/W: pipe wall, pipe plane, water film)")
    PAR(P_T_COND_MIN, "T_cond_min", "degC", 35.0, "Lowest condenser leaving-water temperature (the map's lowest water line)")
    PAR(P_T_COND_MAX, "T_cond_max", "degC", 75.0, "Highest condenser leaving-water temperature: no tank charging above it")
    PAR(P_MOD_MIN, "mod_min", "1", 0.2, "Floor-heating demand below which a running heat pump stops")
    PAR(P_MOD_RESTART, "mod_restart", "1", 0.35, "Floor-heating demand at which a stopped heat pump restarts")
    /* PV and grid */
    PAR(P_V_SOURCE, "V_source", "V", 230.0, "Feeder source voltage (node 1)")
    PAR(P_V_TRIP, "V_trip", "V", 253.0, "Inverter overvoltage trip threshold")
    PAR(P_T_OFF, "t_off", "s", 300.0, "Time an inverter stays off after a trip")
    /* per dwelling */
    NBH_DWELLINGS(DWELLING_VARS)
    /* global integrals */
    GST(XG_E_HP, "E_hp_el", "kWh", "Heat pump electricity of all dwellings since the start")
    GST(XG_E_TANK_HEAT, "E_tank_heat", "kWh", "Heat the heat pumps put into the tanks since the start")
    GST(XG_E_FH_HEAT, "E_fh_heat", "kWh", "Heat the heat pumps put into the floor heating since the start")
    GST(XG_E_LOSS, "E_ohmic_loss", "kWh", "Ohmic losses of the feeder since the start")
    GST(XG_E_IMPORT, "E_import", "kWh", "Energy imported at the feeder head since the start")
    GST(XG_E_EXPORT, "E_export", "kWh", "Energy exported at the feeder head since the start")
    /* the neighbourhood */
    GOUT(O_TIME, "time", "s", "Simulation time")
    GOUT(O_T_OUT, "T_out", "degC", "Outdoor air temperature")
    GOUT(O_HP_KWH, "hp_kwh", "kWh", "Heat pump electricity since the start")
    GOUT(O_HOUSEHOLD_KWH, "household_kwh", "kWh", "Household electricity since the start")
    GOUT(O_CONSUMPTION_KWH, "consumption_kwh", "kWh", "Heat pumps plus households since the start")
    GOUT(O_PV_PRODUCED_KWH, "pv_produced_kwh", "kWh", "PV energy injected since the start")
    GOUT(O_PV_CURTAILED_KWH, "pv_curtailed_kwh", "kWh", "PV energy lost while inverters were tripped")
    GOUT(O_OHMIC_LOSS_KWH, "ohmic_loss_kwh", "kWh", "Feeder ohmic losses since the start")
    GOUT(O_IMPORT_KWH, "import_kwh", "kWh", "Energy imported at the feeder head since the start")
    GOUT(O_EXPORT_KWH, "export_kwh", "kWh", "Energy exported at the feeder head since the start")
    GOUT(O_SELF_CONSUMPTION, "self_consumption_head", "1", "1 - export at the feeder head / PV produced (0 without PV)")
    GOUT(O_DHW_COLD_DRAWS, "dhw_cold_draws", "1", "Draw events delivered below T_mix at some instant")
    GOUT(O_ZONE_DEFICIT_KH, "zone_deficit_kh", "K.h", "Zone temperature deficit below T_set, all dwellings")
    GOUT(O_MAX_VOLTAGE_V, "max_voltage_v", "V", "Highest node voltage of any operating point so far")
    GOUT(O_INVERTER_TRIPS, "inverter_trips", "1", "Inverter disconnections so far")
    GOUT(O_TANK_HEAT_KWH, "tank_heat_kwh", "kWh", "Heat put into the tanks since the start")
    GOUT(O_DRAW_KWH, "draw_kwh", "kWh", "Heat drawn at the taps since the start")
    GOUT(O_TANK_LOSS_KWH, "tank_loss_kwh", "kWh", "Tank heat losses since the start")
    GOUT(O_TANK_ENERGY_KWH, "tank_energy_kwh", "kWh", "Heat stored in all tanks above cold water")
    GOUT(O_FH_HEAT_KWH, "fh_heat_kwh", "kWh", "Heat put into the floor heating since the start")
    GOUT(O_ZONE_GAIN_KWH, "zone_gain_kwh", "kWh", "Solar and internal gains of all zones since the start")
    GOUT(O_ZONE_LOSS_KWH, "zone_loss_kwh", "kWh", "Heat loss of all zones to outdoors since the start")
    GOUT(O_ZONE_ENERGY_KWH, "zone_energy_kwh", "kWh", "Heat in all zones (air, mass, slab) above 0 degC")
    GOUT(O_P_LOSS, "P_loss", "W", "Feeder ohmic losses now")
    GOUT(O_P_HEAD, "P_head", "W", "Power imported at the feeder head now (negative: export)")
    GOUT(O_V_MAX_NOW, "V_max", "V", "Highest node voltage now")
    GOUT(O_V_MIN_NOW, "V_min", "V", "Lowest voltage at a dwelling's connection now")
    GOUT(O_P_PV_SUM, "P_pv_sum", "W", "PV power injected by all dwellings now")
    GOUT(O_P_USE_SUM, "P_use_sum", "W", "Heat pumps plus households of all dwellings now")
    GOUT(O_SLAB_ENERGY_KWH, "slab_energy_kwh", "kWh", "Heat in all floor-heating slabs above 0 degC (part of zone_energy_kwh)")
    GOUT(O_DHW_UNMET_KWH, "dhw_unmet_kwh", "kWh",
         "DHW energy the taps asked for at T_mix and did not get, since the start (the top temperature held from each instant)")
};

#define M_T_TOP(k) O_T_TOP + (k) - 1,
#define M_T_BOTTOM(k) O_T_BOTTOM + (k) - 1,
#define M_V(k) O_V + (k) - 1,
#define M_P_PV(k) O_P_PV + (k) - 1,
#define M_PV_ON(k) O_PV_ON + (k) - 1,
#define M_P_LOAD(k) O_P_LOAD + (k) - 1,
#define M_P_HP(k) O_P_HP + (k) - 1,
#define M_DHW_CMD(k) O_DHW_CMD + (k) - 1,
#define CMD(k) (k) - 1,

/* The interface's order: time, T_out, then each quantity for dwellings 1..33. */
static const int nbh_measurements[] = {
    O_TIME, O_T_OUT,
    NBH_DWELLINGS(M_T_TOP) NBH_DWELLINGS(M_T_BOTTOM) NBH_DWELLINGS(M_V) NBH_DWELLINGS(M_P_PV)
    NBH_DWELLINGS(M_PV_ON) NBH_DWELLINGS(M_P_LOAD) NBH_DWELLINGS(M_P_HP) NBH_DWELLINGS(M_DHW_CMD)
};
static const int nbh_commands[] = {NBH_DWELLINGS(CMD)};

static const char *const nbh_string_params[] = {"scenario"};
static const char *const nbh_string_param_descriptions[] = {
    "Scenario directory (scenario.json, profiles.csv) written by `pyctrl neighborhood scenario`"};

/* ---- helpers ---- */

static int mode_of(const double *u, int k)
{
    return u[k] >= 0.5; /* NaN reads as 0: the floor heating keeps the heat pump */
}

static double hp_power(const nbh_hp *hp, int dhw)
{
    return dhw ? hp->p_dhw : hp->p_fh;
}

/* The feeder solution for the held values and these commands (memoised). */
static const feeder_solution *grid_for(const nbh_data *d, const double *p, const double *u)
{
    nbh_grid *g = d->grid;
    const nbh_held *h = &d->held;
    unsigned char mode[NBH_N];
    double p_inj[FEEDER_N_NODES];
    int k;

    for (k = 0; k < NBH_N; k++) {
        mode[k] = (unsigned char)mode_of(u, k);
    }
    if (g->valid && g->key == d->generation && memcmp(mode, g->mode, sizeof mode) == 0) {
        return &g->sol;
    }
    p_inj[0] = 0.0;
    for (k = 0; k < NBH_N; k++) {
        p_inj[k + 1] = h->pv_on[k] * h->p_pv_avail[k] - h->p_load[k] - hp_power(&h->hp[k], mode[k]);
    }
    g->valid = 0;
    if (feeder_solve(p_inj, p[P_V_SOURCE], &g->sol, g->err, (int)sizeof g->err) != 0) {
        g->failed = 1;
        return NULL;
    }
    for (k = 0; k < FEEDER_N_NODES; k++) {
        if (g->sol.v[k] > g->v_max_seen) {
            g->v_max_seen = g->sol.v[k];
        }
    }
    memcpy(g->mode, mode, sizeof mode);
    g->key = d->generation;
    g->valid = 1;
    return &g->sol;
}

/* ---- setup ---- */

static const char *param_name(int index)
{
    size_t i;
    for (i = 0; i < sizeof nbh_vars / sizeof nbh_vars[0]; i++) {
        if (nbh_vars[i].causality == PYCTRL_PARAMETER && nbh_vars[i].index == index) {
            return nbh_vars[i].name;
        }
    }
    return "?";
}

static int check_params(const double *p, char *err, int err_cap)
{
    static const int positive[] = {P_C_AIR, P_C_MASS, P_C_SLAB, P_G_AM, P_G_AS, P_V_TANK, P_H_TANK, P_K_WATER,
                                   P_Q_NOM, P_FH_BAND, P_V_SOURCE, P_M_HP, P_UA_HX, P_UA_FH};
    size_t i;
    for (i = 0; i < sizeof positive / sizeof positive[0]; i++) {
        if (!(p[positive[i]] > 0.0)) {
            snprintf(err, (size_t)err_cap, "parameter %s must be > 0, got %g", param_name(positive[i]),
                     p[positive[i]]);
            return -1;
        }
    }
    if (p[P_HX_FIRST] != floor(p[P_HX_FIRST]) || p[P_HX_FIRST] < 1.0 || p[P_HX_FIRST] > NBH_LAYERS) {
        snprintf(err, (size_t)err_cap, "parameter hx_first must be a layer number 1..%d, got %g", NBH_LAYERS,
                 p[P_HX_FIRST]);
        return -1;
    }
    if (!(p[P_T_COND_MAX] > p[P_T_COND_MIN])) {
        snprintf(err, (size_t)err_cap, "parameter T_cond_max (%g) must be above T_cond_min (%g)", p[P_T_COND_MAX],
                 p[P_T_COND_MIN]);
        return -1;
    }
    if (!(p[P_T_MIX] > p[P_T_COLD])) {
        snprintf(err, (size_t)err_cap, "parameter T_mix (%g) must be above T_cold (%g)", p[P_T_MIX], p[P_T_COLD]);
        return -1;
    }
    if (p[P_UA_AIR] < 0.0 || p[P_UA_MASS] < 0.0 || p[P_UA_TANK] < 0.0 || p[P_K_MIX] < 0.0 || p[P_A_SOL] < 0.0 ||
        p[P_T_OFF] < 0.0) {
        snprintf(err, (size_t)err_cap, "parameters UA_air, UA_mass, UA_tank, K_mix, A_sol and t_off must be >= 0");
        return -1;
    }
    if (p[P_F_SOL_AIR] < 0.0 || p[P_F_SOL_AIR] > 1.0 || p[P_F_INT_AIR] < 0.0 || p[P_F_INT_AIR] > 1.0 ||
        !(p[P_MOD_MIN] >= 0.0 && p[P_MOD_MIN] <= p[P_MOD_RESTART] && p[P_MOD_RESTART] <= 1.0)) {
        snprintf(err, (size_t)err_cap,
                 "parameters f_sol_air and f_int_air must be in 0..1 and 0 <= mod_min <= mod_restart <= 1");
        return -1;
    }
    return 0;
}

static void nbh_teardown(void *data)
{
    nbh_data *d = data;
    if (d == NULL) {
        return;
    }
    nbh_scenario_free(&d->sc);
    free(d->grid);
    free(d);
}

static int nbh_setup(const double *p, const char *const *strings, void **data, char *err, int err_cap)
{
    nbh_data *d = NULL;
    int k;
    *data = NULL;
    if (check_params(p, err, err_cap) != 0) {
        goto fail;
    }
    d = calloc(1, sizeof *d);
    if (d == NULL || (d->grid = calloc(1, sizeof *d->grid)) == NULL) {
        snprintf(err, (size_t)err_cap, "out of memory for the neighbourhood's data");
        goto fail;
    }
    if (nbh_scenario_read(strings[0], &d->sc, err, err_cap) != 0) {
        goto fail;
    }
    for (k = 0; k < NBH_N; k++) {
        d->held.pv_on[k] = 1.0;
    }
    *data = d;
    return 0;

fail:
    nbh_teardown(d);
    return -1;
}

/* ---- equations ---- */

static int nbh_initial_state(const void *data, const double *p, double t0, double *x0)
{
    int k, i;
    (void)data;
    (void)t0;
    memset(x0, 0, NBH_NX * sizeof *x0);
    for (k = 0; k < NBH_N; k++) {
        double *xd = x0 + XI(k, 0);
        xd[XD_T_AIR] = p[P_T_AIR_START];
        xd[XD_T_MASS] = p[P_T_MASS_START];
        xd[XD_T_SLAB] = p[P_T_SLAB_START];
        for (i = 0; i < NBH_LAYERS; i++) {
            xd[XD_T_TANK + i] = p[P_T_TANK_START];
        }
    }
    return 0;
}

/* Dwelling k's states xd (NBH_NXD of them) given what is held: the only
 * coupling between dwellings is the feeder, which is held too, so this is
 * all a dwelling's derivatives need (the harness may integrate each
 * dwelling on its own: pyctrl_model.block_derivatives). */
static void dwelling_derivatives(const nbh_held *h, const double *p, int k, int dhw, const double *xd, double *dxd)
{
    const double q_tank = dhw ? h->hp[k].q_dhw : 0.0;
    const double q_fh = dhw ? 0.0 : h->hp[k].q_fh;
    double q_loss;
    nbh_tank_derivatives(p, h->dhw_lpm[k], h->hot_fraction[k], q_tank, xd, dxd, &q_loss);
    nbh_zone_derivatives(p, h->t_out, p[P_A_SOL] * h->i_sol, h->q_int[k], h->t_set[k], q_fh, q_loss, xd, dxd);
}

static int nbh_block_derivatives(const void *data, const double *p, double t, int k, const double *xd,
                                 const double *u, double *dxd)
{
    const nbh_data *d = data;
    (void)t;
    dwelling_derivatives(&d->held, p, k, mode_of(u, k), xd, dxd);
    return 0;
}

static int nbh_derivatives(const void *data, const double *p, double t, const double *x, const double *u,
                           double *dx)
{
    const nbh_data *d = data;
    const nbh_held *h = &d->held;
    const feeder_solution *sol;
    double p_hp = 0.0, q_tank_sum = 0.0, q_fh_sum = 0.0;
    int k;
    (void)t;

    for (k = 0; k < NBH_N; k++) {
        const int dhw = mode_of(u, k);
        dwelling_derivatives(h, p, k, dhw, x + XI(k, 0), dx + XI(k, 0));
        p_hp += hp_power(&h->hp[k], dhw);
        q_tank_sum += dhw ? h->hp[k].q_dhw : 0.0;
        q_fh_sum += dhw ? 0.0 : h->hp[k].q_fh;
    }
    sol = grid_for(d, p, u);
    if (sol == NULL) {
        return -1;
    }
    dx[NBH_XG0 + XG_E_HP] = p_hp / NBH_J_PER_KWH;
    dx[NBH_XG0 + XG_E_TANK_HEAT] = q_tank_sum / NBH_J_PER_KWH;
    dx[NBH_XG0 + XG_E_FH_HEAT] = q_fh_sum / NBH_J_PER_KWH;
    dx[NBH_XG0 + XG_E_LOSS] = sol->loss_w / NBH_J_PER_KWH;
    dx[NBH_XG0 + XG_E_IMPORT] = (sol->p_head_w > 0.0 ? sol->p_head_w : 0.0) / NBH_J_PER_KWH;
    dx[NBH_XG0 + XG_E_EXPORT] = (sol->p_head_w < 0.0 ? -sol->p_head_w : 0.0) / NBH_J_PER_KWH;
    return 0;
}

/* Rates of the integrals summed at instants (W), from the held values. */
static void instant_rates(const double *p, const nbh_held *h, double *pv, double *curt, double *load, double *gain)
{
    int k;
    *pv = *curt = *load = *gain = 0.0;
    for (k = 0; k < NBH_N; k++) {
        *pv += h->pv_on[k] * h->p_pv_avail[k];
        *curt += (1.0 - h->pv_on[k]) * h->p_pv_avail[k];
        *load += h->p_load[k];
        *gain += p[P_A_SOL] * h->i_sol + h->q_int[k];
    }
}

static int nbh_outputs(const void *data, const double *p, double t, const double *x, const double *u, double *out)
{
    const nbh_data *d = data;
    const nbh_held *h = &d->held;
    const double *xg = x + NBH_XG0;
    const feeder_solution *sol = grid_for(d, p, u);
    double r_pv, r_curt, r_load, r_gain, dt;
    double deficit = 0.0, draw = 0.0, tank_loss = 0.0, tank_energy = 0.0, zone_loss = 0.0, zone_energy = 0.0;
    double v_max = 0.0, v_min = HUGE_VAL, pv_sum = 0.0, use_sum = 0.0, slab_energy = 0.0, pv_kwh;
    int k;

    if (sol == NULL) {
        return -1;
    }
    out[O_TIME] = t;
    out[O_T_OUT] = h->t_out;
    for (k = 0; k < NBH_N; k++) {
        const double *xd = x + XI(k, 0);
        const nbh_hp *hp = &h->hp[k];
        const int dhw = mode_of(u, k);
        const double q = dhw ? hp->q_dhw : hp->q_fh;
        out[O_T_TOP + k] = xd[XD_T_TANK];
        out[O_T_BOTTOM + k] = xd[XD_T_TANK + NBH_SENSOR_BOTTOM - 1];
        out[O_V + k] = sol->v[k + 1];
        out[O_P_PV + k] = h->pv_on[k] * h->p_pv_avail[k];
        out[O_PV_ON + k] = h->pv_on[k];
        out[O_P_LOAD + k] = h->p_load[k];
        out[O_P_HP + k] = hp_power(hp, dhw);
        out[O_DHW_CMD + k] = dhw;
        out[O_COP + k] = q > 0.0 ? (dhw ? hp->cop_dhw : hp->cop_fh) : 0.0;
        out[O_Q_HP + k] = q;
        out[O_T_COND + k] = dhw ? hp->t_cond_dhw : hp->t_cond_fh;
        /* an integral of a non-negative rate; BDF may leave it at -1e-22 */
        deficit += xd[XD_DEFICIT] > 0.0 ? xd[XD_DEFICIT] : 0.0;
        draw += xd[XD_E_DRAW];
        tank_loss += xd[XD_E_TANK_LOSS];
        tank_energy += nbh_tank_energy(p, xd);
        zone_loss += xd[XD_E_ZONE_LOSS];
        zone_energy += p[P_C_AIR] * xd[XD_T_AIR] + p[P_C_MASS] * xd[XD_T_MASS] + p[P_C_SLAB] * xd[XD_T_SLAB];
        slab_energy += p[P_C_SLAB] * xd[XD_T_SLAB];
        v_min = fmin(v_min, out[O_V + k]);
        pv_sum += out[O_P_PV + k];
        use_sum += out[O_P_HP + k] + out[O_P_LOAD + k];
    }
    for (k = 0; k < FEEDER_N_NODES; k++) {
        if (sol->v[k] > v_max) {
            v_max = sol->v[k];
        }
    }
    instant_rates(p, h, &r_pv, &r_curt, &r_load, &r_gain);
    dt = d->started ? t - d->t_last : 0.0;
    pv_kwh = (d->e_pv + r_pv * dt) / NBH_J_PER_KWH;
    out[O_HP_KWH] = xg[XG_E_HP];
    out[O_HOUSEHOLD_KWH] = (d->e_load + r_load * dt) / NBH_J_PER_KWH;
    out[O_CONSUMPTION_KWH] = out[O_HP_KWH] + out[O_HOUSEHOLD_KWH];
    out[O_PV_PRODUCED_KWH] = pv_kwh;
    out[O_PV_CURTAILED_KWH] = (d->e_curt + r_curt * dt) / NBH_J_PER_KWH;
    out[O_OHMIC_LOSS_KWH] = xg[XG_E_LOSS];
    out[O_IMPORT_KWH] = xg[XG_E_IMPORT];
    out[O_EXPORT_KWH] = xg[XG_E_EXPORT];
    out[O_SELF_CONSUMPTION] = pv_kwh > 0.0 ? 1.0 - xg[XG_E_EXPORT] / pv_kwh : 0.0;
    out[O_DHW_COLD_DRAWS] = d->cold_draws;
    out[O_ZONE_DEFICIT_KH] = deficit;
    out[O_MAX_VOLTAGE_V] = d->grid->v_max_seen;
    out[O_INVERTER_TRIPS] = d->trips;
    out[O_TANK_HEAT_KWH] = xg[XG_E_TANK_HEAT];
    out[O_DRAW_KWH] = draw;
    out[O_TANK_LOSS_KWH] = tank_loss;
    out[O_TANK_ENERGY_KWH] = tank_energy / NBH_J_PER_KWH;
    out[O_FH_HEAT_KWH] = xg[XG_E_FH_HEAT];
    out[O_ZONE_GAIN_KWH] = (d->e_gain + r_gain * dt) / NBH_J_PER_KWH;
    out[O_ZONE_LOSS_KWH] = zone_loss;
    out[O_ZONE_ENERGY_KWH] = zone_energy / NBH_J_PER_KWH;
    out[O_P_LOSS] = sol->loss_w;
    out[O_P_HEAD] = sol->p_head_w;
    out[O_V_MAX_NOW] = v_max;
    out[O_V_MIN_NOW] = v_min;
    out[O_P_PV_SUM] = pv_sum;
    out[O_P_USE_SUM] = use_sum;
    out[O_SLAB_ENERGY_KWH] = slab_energy / NBH_J_PER_KWH;
    out[O_DHW_UNMET_KWH] = (d->e_unmet + d->unmet_w * dt) / NBH_J_PER_KWH;
    return 0;
}

/* ---- the discrete part: every 60 s ---- */

/* A cold draw: a draw event (a run of steps with taps open) that delivers
 * below T_mix at one of the instants that start, continue or end it.
 * Counted once per event. */
static void count_cold_draws(nbh_data *d, const double *p, const double *x, const nbh_held *next)
{
    int k;
    for (k = 0; k < NBH_N; k++) {
        const int was = d->draw_active[k], now = next->dhw_lpm[k] > 0.0;
        if (!was && now) {
            d->draw_cold[k] = 0;
        }
        if ((was || now) && !d->draw_cold[k] && x[XI(k, XD_T_TANK)] < p[P_T_MIX]) {
            d->draw_cold[k] = 1;
            d->cold_draws += 1.0;
        }
        d->draw_active[k] = (unsigned char)now;
        if (!now) {
            d->draw_cold[k] = 0;
        }
    }
}

static int nbh_update(void *data, const double *p, double t, const double *x, const double *u)
{
    nbh_data *d = data;
    nbh_held next;
    const double *row;
    const double slack = 1e-6 * (1.0 + fabs(d->sc.stop));
    const feeder_solution *sol;
    long j;
    int k, trips;

    if (t < d->sc.start - slack || t > d->sc.stop + slack) {
        /* The harness reports only that the update failed; the reason
         * goes to stderr so the user learns which times the scenario has. */
        fprintf(stderr,
                "neighborhood: t = %.17g s is outside the scenario (start %.17g, stop %.17g); run with "
                "--start-time/--stop-time within it (see scenario.json)\n",
                t, d->sc.start, d->sc.stop);
        return -1;
    }
    if (d->started) {
        double r_pv, r_curt, r_load, r_gain, dt = t - d->t_last;
        instant_rates(p, &d->held, &r_pv, &r_curt, &r_load, &r_gain);
        d->e_pv += r_pv * dt;
        d->e_curt += r_curt * dt;
        d->e_load += r_load * dt;
        d->e_gain += r_gain * dt;
        d->e_unmet += d->unmet_w * dt;
    }
    j = (long)floor((t - d->sc.start) / d->sc.step + 1e-9);
    if (j < 0) {
        j = 0;
    }
    if (j >= d->sc.n_rows) {
        j = d->sc.n_rows - 1; /* t = stop: nothing is integrated past it */
    }
    {
        char why[256];
        row = nbh_scenario_row(&d->sc, j, why, (int)sizeof why);
        if (row == NULL) {
            fprintf(stderr, "neighborhood: at t = %.17g s: %s\n", t, why);
            return -1;
        }
    }

    next = d->held;
    next.t_out = row[C_T_OUT];
    next.i_sol = row[C_I_SOL];
    for (k = 0; k < NBH_N; k++) {
        const double *xd = x + XI(k, 0);
        double demand;
        next.p_pv_avail[k] = row[C_PV + k];
        next.p_load[k] = row[C_LOAD + k];
        next.dhw_lpm[k] = row[C_DHW + k];
        next.t_set[k] = row[C_T_SET + k];
        next.q_int[k] = row[C_Q_INT + k];
        next.hot_fraction[k] = nbh_tank_hot_fraction(p, xd[XD_T_TANK]);
        demand = nbh_fh_demand(p, xd[XD_T_AIR], next.t_set[k]);
        if (d->fh_running[k] ? demand < p[P_MOD_MIN] : demand < p[P_MOD_RESTART]) {
            d->fh_running[k] = 0;
        } else {
            d->fh_running[k] = 1;
        }
        nbh_hp_operating_point(p, xd, next.t_out, d->fh_running[k] ? demand : 0.0, &next.hp[k]);
    }
    count_cold_draws(d, p, x, &next);
    d->unmet_w = 0.0;
    for (k = 0; k < NBH_N; k++) {
        const double lack = p[P_T_MIX] - x[XI(k, XD_T_TANK)];
        if (next.dhw_lpm[k] > 0.0 && lack > 0.0) {
            d->unmet_w += NBH_RHO_WATER * next.dhw_lpm[k] / 60000.0 * NBH_CP_WATER * lack;
        }
    }
    nbh_inverters_reconnect(t, next.pv_on, d->pv_off_until);

    /* Trip check at the operating point just reached, then the post-trip
     * point the next interval runs at. */
    {
        const int changed = !d->started || memcmp(&next, &d->held, sizeof next) != 0;
        d->held = next;
        d->generation++;
        sol = grid_for(d, p, u);
        if (sol == NULL) {
            fprintf(stderr, "neighborhood: at t = %.17g s: %s\n", t, d->grid->err);
            return -1;
        }
        trips = nbh_inverters_check(p, t, sol->v, d->held.p_pv_avail, d->held.pv_on, d->pv_off_until);
        if (trips > 0) {
            d->trips += trips;
            d->generation++;
            if (grid_for(d, p, u) == NULL) {
                fprintf(stderr, "neighborhood: at t = %.17g s: %s\n", t, d->grid->err);
                return -1;
            }
        }
        d->row = j;
        d->t_last = t;
        d->started = 1;
        return changed || trips > 0;
    }
}

/* Beyond the defaults by unit (csrc/sim/ranges.c).  dhw_cmd is read as a
 * switch (>= 0.5 charges), so a value outside 0..1 acts as 0 or 1. */
static const pyctrl_model_range nbh_ranges[] = {
    {"f_sol_air", 0.0, 1.0, 0}, {"f_int_air", 0.0, 1.0, 0}, {"FH_band", 0.0, 20.0, 1},
    {"hx_first", 1.0, 10.0, 0}, {"m_hp", 0.0, 10.0, 1}, {"UA_hx", 0.0, 1.0e5, 1}, {"UA_fh", 0.0, 1.0e5, 1},
    {"T_cond_min", 0.0, 100.0, 0}, {"T_cond_max", 0.0, 100.0, 0},
    {"mod_min", 0.0, 1.0, 0}, {"mod_restart", 0.0, 1.0, 0},
    {"V_source", 0.0, 1000.0, 1}, {"V_trip", 0.0, 1000.0, 1},
    {"t_off", 0.0, 86400.0, 0}, {"A_sol", 0.0, 1000.0, 0},
    {"dhw_cmd[*", 0.0, 1.0, 0},
};

const pyctrl_model pyctrl_model_neighborhood = {
    "neighborhood",
    "33 dwellings (zone, floor heating, DHW tank, heat pump, PV) on the IEEE 34-node LV feeder; "
    "reads a scenario directory (--param scenario=DIR)",
    NBH_NP, NBH_NX, NBH_N, NBH_NO,
    nbh_vars, (int)(sizeof nbh_vars / sizeof nbh_vars[0]),
    nbh_measurements, (int)(sizeof nbh_measurements / sizeof nbh_measurements[0]),
    nbh_commands, (int)(sizeof nbh_commands / sizeof nbh_commands[0]),
    nbh_string_params, nbh_string_param_descriptions, 1,
    nbh_setup, nbh_teardown,
    nbh_initial_state,
    nbh_derivatives,
    nbh_outputs,
    NBH_STEP, nbh_update,
    NBH_HALF_BANDWIDTH,
    nbh_ranges, (int)(sizeof nbh_ranges / sizeof nbh_ranges[0]),
    NBH_N, NBH_NXD, nbh_block_derivatives,
};
