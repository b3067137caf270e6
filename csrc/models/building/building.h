/*
 * building.h - the shared building part of the "building" and "hydronic"
 * models: three zones in a row, each with a south window, multi-layer
 * walls, floor slab on ground and flat roof discretised in finite volumes,
 * driven by weather (weather.h).  One source of truth: both models take
 * their parameters, states and outputs from the lists here and their
 * equations from building.c, and only add how heat enters the zones.
 *
 * SPDX-License-Identifier: BSD-3-Clause
 *
 * Plan (looking down, north up):      N
 *                  +--------+--------+--------+
 *              W   | zone 1 | zone 2 | zone 3 |   E
 *                  +--win---+--win---+--win---+
 *                                     S
 * Each zone: width `zone_width` (E-W), depth `zone_depth` (N-S), height
 * `zone_height`.  Zone 1 has exterior walls S (minus the window), N, W;
 * zone 2 S, N; zone 3 S, N, E.  Internal walls 1|2 and 2|3.  All zones have
 * a floor on ground and a flat roof.  16 constructions in all.
 *
 * Equations (per zone z; A areas, G conductances in W/K, C capacities J/K):
 *   C_air dT_air/dt = sum_w G_in,w (T_w,1 - T_air) + G_f (T_f - T_air)
 *                     + (U_win A_win + G_vent)(T_out - T_air) + Q_z
 *   C_f   dT_f/dt   = G_f (T_air - T_f) + g A_win I_south     (sun on furniture)
 * Each construction is a chain of NC = 9 finite volumes (cells), counted
 * from the inside; cell j has capacity C_j = rho c dx A and neighbours are
 * joined by G = A / (dx_j/(2 lambda_j) + dx_j+1/(2 lambda_j+1)):
 *   C_j dT_j/dt = G_j-1,j (T_j-1 - T_j) + G_j,j+1 (T_j+1 - T_j)
 * Inside: G_in = A / (1/h_in + dx_1/(2 lambda_1)) to the zone air.
 * Outside: exterior walls and the roof see sol-air,
 *   q = A (T_out + alpha I / h_out - T_9) / (1/h_out + dx_9/(2 lambda_9)),
 * with I the irradiance on that plane (isotropic sky, ground albedo); the
 * floor's last cell (soil) sees T_ground through half a cell; an internal
 * wall's last cell sees the next zone's air through G_in.
 * Long-wave exchange with the sky is neglected.
 *
 * Energy accounting (states, kWh): E_sun = integral of the absorbed and
 * transmitted sun, E_out = integral of the heat leaving the envelope (to
 * outdoor air, ventilation, ground).  With E_heat (each model's own) the
 * balance E_heat + E_sun - E_out = U(t) - U(0) holds, U = sum C_i T_i.
 *
 * State order (banded Jacobian, half-bandwidth 7): zone by zone, each
 * zone's block is [air, furniture, then its walls' cells level by level:
 * cell 1 of every wall, cell 2 of every wall, ...].  Neighbouring cells of
 * a wall are then k (walls in the zone, <= 6) apart, the air is within
 * k+1 of the inner cells, and an internal wall is the last wall of the
 * zone before the one it separates from, so its outer cell (the last
 * state of the block) sits next to that zone's air (the next state).
 */
#ifndef PYCTRL_MODELS_BUILDING_H
#define PYCTRL_MODELS_BUILDING_H

#include "pyctrl_model.h"
#include "../weather.h"

#define BLD_ZONES 3
#define BLD_NC 9     /* cells per construction */
#define BLD_WALLS 16 /* constructions */
#define BLD_HALF_BANDWIDTH 7

/* ---- parameters: X(enum, name, unit, default, description) ---- */
#define BLD_PARAMS(X)                                                                                          \
    X(P_ZONE_WIDTH, "zone_width", "m", 5.0, "Width of each zone (east-west)")                                   \
    X(P_ZONE_DEPTH, "zone_depth", "m", 6.0, "Depth of each zone (north-south)")                                 \
    X(P_ZONE_HEIGHT, "zone_height", "m", 2.7, "Height of each zone")                                            \
    X(P_A_WIN1, "A_win1", "m2", 4.0, "Window area of zone 1 (south)")                                           \
    X(P_A_WIN2, "A_win2", "m2", 4.0, "Window area of zone 2 (south)")                                           \
    X(P_A_WIN3, "A_win3", "m2", 4.0, "Window area of zone 3 (south)")                                           \
    X(P_U_WIN, "U_win", "W/(m2.K)", 1.8, "Window U-value (glazing and frame)")                                  \
    X(P_G_WIN, "g_win", "1", 0.6, "Window solar energy transmittance (g-value)")                                \
    X(P_H_IN, "h_in", "W/(m2.K)", 7.7, "Inside surface coefficient (convection and radiation)")                 \
    X(P_H_OUT, "h_out", "W/(m2.K)", 25.0, "Outside surface coefficient")                                        \
    X(P_ALPHA_WALL, "alpha_wall", "1", 0.6, "Solar absorptance of the exterior wall surface")                   \
    X(P_ALPHA_ROOF, "alpha_roof", "1", 0.8, "Solar absorptance of the roof surface")                            \
    X(P_ALBEDO, "albedo", "1", 0.2, "Ground reflectance for irradiance on walls")                               \
    X(P_N_VENT, "n_vent", "1/h", 0.5, "Air changes per hour (ventilation and infiltration)")                    \
    X(P_RHO_CP_AIR, "rho_cp_air", "J/(m3.K)", 1200.0, "Volumetric heat capacity of air")                        \
    X(P_C_FURN, "C_furn", "J/K", 5.0e5, "Heat capacity of furniture and internal mass per zone")               \
    X(P_G_FURN, "G_furn", "W/K", 150.0, "Conductance between zone air and furniture")                          \
    X(P_Q_NOM, "Q_nom", "W", 2000.0, "Nominal heater power per zone (building model: Q = y * Q_nom)")          \
    X(P_T_GROUND, "T_ground", "degC", 10.0, "Undisturbed ground temperature below the soil layer")             \
    X(P_T_START, "T_start", "degC", 20.0, "Initial zone air and furniture temperature (walls: steady profile to outside)")         \
    X(P_EXT_PL_D, "ext.plaster.d", "m", 0.015, "Exterior wall: inner plaster thickness (1 cell)")             \
    X(P_EXT_PL_L, "ext.plaster.lambda", "W/(m.K)", 0.52, "Exterior wall: plaster conductivity")                \
    X(P_EXT_PL_R, "ext.plaster.rho", "kg/m3", 1300.0, "Exterior wall: plaster density")                        \
    X(P_EXT_PL_C, "ext.plaster.c", "J/(kg.K)", 1000.0, "Exterior wall: plaster specific heat")                 \
    X(P_EXT_BI_D, "ext.brick_in.d", "m", 0.14, "Exterior wall: inner brick leaf thickness (3 cells)")          \
    X(P_EXT_BI_L, "ext.brick_in.lambda", "W/(m.K)", 0.6, "Exterior wall: inner brick conductivity")            \
    X(P_EXT_BI_R, "ext.brick_in.rho", "kg/m3", 1500.0, "Exterior wall: inner brick density")                   \
    X(P_EXT_BI_C, "ext.brick_in.c", "J/(kg.K)", 840.0, "Exterior wall: inner brick specific heat")             \
    X(P_EXT_IN_D, "ext.insulation.d", "m", 0.08, "Exterior wall: mineral wool thickness (3 cells)")            \
    X(P_EXT_IN_L, "ext.insulation.lambda", "W/(m.K)", 0.035, "Exterior wall: insulation conductivity")         \
    X(P_EXT_IN_R, "ext.insulation.rho", "kg/m3", 30.0, "Exterior wall: insulation density")                    \
    X(P_EXT_IN_C, "ext.insulation.c", "J/(kg.K)", 1030.0, "Exterior wall: insulation specific heat")           \
    X(P_EXT_BO_D, "ext.brick_out.d", "m", 0.09, "Exterior wall: facing brick thickness (2 cells)")             \
    X(P_EXT_BO_L, "ext.brick_out.lambda", "W/(m.K)", 0.9, "Exterior wall: facing brick conductivity")          \
    X(P_EXT_BO_R, "ext.brick_out.rho", "kg/m3", 1800.0, "Exterior wall: facing brick density")                 \
    X(P_EXT_BO_C, "ext.brick_out.c", "J/(kg.K)", 840.0, "Exterior wall: facing brick specific heat")           \
    X(P_INT_PL_D, "int.plaster.d", "m", 0.015, "Internal wall: plaster thickness, each side (1 cell each)")    \
    X(P_INT_PL_L, "int.plaster.lambda", "W/(m.K)", 0.52, "Internal wall: plaster conductivity")                \
    X(P_INT_PL_R, "int.plaster.rho", "kg/m3", 1300.0, "Internal wall: plaster density")                        \
    X(P_INT_PL_C, "int.plaster.c", "J/(kg.K)", 1000.0, "Internal wall: plaster specific heat")                 \
    X(P_INT_BR_D, "int.brick.d", "m", 0.14, "Internal wall: brick thickness (7 cells)")                        \
    X(P_INT_BR_L, "int.brick.lambda", "W/(m.K)", 0.6, "Internal wall: brick conductivity")                     \
    X(P_INT_BR_R, "int.brick.rho", "kg/m3", 1500.0, "Internal wall: brick density")                            \
    X(P_INT_BR_C, "int.brick.c", "J/(kg.K)", 840.0, "Internal wall: brick specific heat")                      \
    X(P_FL_SC_D, "floor.screed.d", "m", 0.06, "Floor: screed thickness (2 cells)")                             \
    X(P_FL_SC_L, "floor.screed.lambda", "W/(m.K)", 1.4, "Floor: screed conductivity")                          \
    X(P_FL_SC_R, "floor.screed.rho", "kg/m3", 2000.0, "Floor: screed density")                                 \
    X(P_FL_SC_C, "floor.screed.c", "J/(kg.K)", 1000.0, "Floor: screed specific heat")                          \
    X(P_FL_CO_D, "floor.concrete.d", "m", 0.15, "Floor: concrete slab thickness (2 cells)")                    \
    X(P_FL_CO_L, "floor.concrete.lambda", "W/(m.K)", 2.3, "Floor: concrete conductivity")                      \
    X(P_FL_CO_R, "floor.concrete.rho", "kg/m3", 2400.0, "Floor: concrete density")                             \
    X(P_FL_CO_C, "floor.concrete.c", "J/(kg.K)", 1000.0, "Floor: concrete specific heat")                      \
    X(P_FL_IN_D, "floor.insulation.d", "m", 0.08, "Floor: insulation (XPS) thickness (2 cells)")               \
    X(P_FL_IN_L, "floor.insulation.lambda", "W/(m.K)", 0.035, "Floor: insulation conductivity")                \
    X(P_FL_IN_R, "floor.insulation.rho", "kg/m3", 35.0, "Floor: insulation density")                           \
    X(P_FL_IN_C, "floor.insulation.c", "J/(kg.K)", 1450.0, "Floor: insulation specific heat")                  \
    X(P_FL_SO_D, "floor.soil.d", "m", 1.0, "Floor: soil layer thickness down to T_ground (3 cells)")           \
    X(P_FL_SO_L, "floor.soil.lambda", "W/(m.K)", 1.5, "Floor: soil conductivity")                              \
    X(P_FL_SO_R, "floor.soil.rho", "kg/m3", 1600.0, "Floor: soil density")                                     \
    X(P_FL_SO_C, "floor.soil.c", "J/(kg.K)", 1000.0, "Floor: soil specific heat")                              \
    X(P_RF_PL_D, "roof.plaster.d", "m", 0.01, "Roof: ceiling plaster thickness (1 cell)")                      \
    X(P_RF_PL_L, "roof.plaster.lambda", "W/(m.K)", 0.52, "Roof: plaster conductivity")                         \
    X(P_RF_PL_R, "roof.plaster.rho", "kg/m3", 1300.0, "Roof: plaster density")                                 \
    X(P_RF_PL_C, "roof.plaster.c", "J/(kg.K)", 1000.0, "Roof: plaster specific heat")                          \
    X(P_RF_CO_D, "roof.concrete.d", "m", 0.15, "Roof: concrete deck thickness (3 cells)")                      \
    X(P_RF_CO_L, "roof.concrete.lambda", "W/(m.K)", 2.3, "Roof: concrete conductivity")                        \
    X(P_RF_CO_R, "roof.concrete.rho", "kg/m3", 2400.0, "Roof: concrete density")                               \
    X(P_RF_CO_C, "roof.concrete.c", "J/(kg.K)", 1000.0, "Roof: concrete specific heat")                        \
    X(P_RF_IN_D, "roof.insulation.d", "m", 0.12, "Roof: insulation (PIR) thickness (4 cells)")                 \
    X(P_RF_IN_L, "roof.insulation.lambda", "W/(m.K)", 0.025, "Roof: insulation conductivity")                  \
    X(P_RF_IN_R, "roof.insulation.rho", "kg/m3", 30.0, "Roof: insulation density")                             \
    X(P_RF_IN_C, "roof.insulation.c", "J/(kg.K)", 1400.0, "Roof: insulation specific heat")                    \
    X(P_RF_ME_D, "roof.membrane.d", "m", 0.01, "Roof: bituminous membrane thickness (1 cell)")                 \
    X(P_RF_ME_L, "roof.membrane.lambda", "W/(m.K)", 0.23, "Roof: membrane conductivity")                       \
    X(P_RF_ME_R, "roof.membrane.rho", "kg/m3", 1100.0, "Roof: membrane density")                               \
    X(P_RF_ME_C, "roof.membrane.c", "J/(kg.K)", 1000.0, "Roof: membrane specific heat")                        \
    X(P_W_LAT, "weather_latitude", "deg", 50.8, "Latitude for the default weather (a file gives its own)")    \
    X(P_W_LON, "weather_longitude", "deg", 4.36, "Longitude for the default weather (east positive)")          \
    X(P_W_TZ, "weather_time_zone", "h", 1.0, "Time zone of local standard time for the default weather")       \
    X(P_W_T_MEAN, "weather_T_mean", "degC", 10.5, "Default weather: yearly mean outdoor temperature")          \
    X(P_W_T_YEAR, "weather_T_year_amp", "K", 7.0, "Default weather: seasonal amplitude (coldest Jan 15)")      \
    X(P_W_T_DAY, "weather_T_day_amp", "K", 3.0, "Default weather: daily amplitude (warmest 15:00)")            \
    X(P_W_CLEAR, "weather_clearness", "1", 0.55, "Default weather: fraction of the clear-sky beam that passes")

#define BLD_ENUM_(id, name, unit, start, desc) id,
enum { BLD_PARAMS(BLD_ENUM_) BLD_NP };

#define BLD_PARAM_ROW_(id, name, unit, start, desc) {name, PYCTRL_PARAMETER, id, unit, start, desc},
/** The building's rows of a model's variable table (parameters). */
#define BLD_PARAM_ROWS BLD_PARAMS(BLD_PARAM_ROW_)

/* ---- states ---- */
/* Zone blocks: base index and number of walls k of each zone. */
#define BLD_Z1_BASE 0
#define BLD_Z1_K 6
#define BLD_Z2_BASE (BLD_Z1_BASE + 2 + BLD_NC * BLD_Z1_K) /* 56 */
#define BLD_Z2_K 5
#define BLD_Z3_BASE (BLD_Z2_BASE + 2 + BLD_NC * BLD_Z2_K) /* 103 */
#define BLD_Z3_K 5
#define BLD_NX_PHYS (BLD_Z3_BASE + 2 + BLD_NC * BLD_Z3_K) /* 150 */
#define BLD_X_E_SUN BLD_NX_PHYS
#define BLD_X_E_OUT (BLD_NX_PHYS + 1)
#define BLD_NX (BLD_NX_PHYS + 2) /* building states; models add theirs after */

/* Cell d (1..9) of wall slot w in a zone block. */
#define BLD_NODE_INDEX(base, k, w, d) ((base) + 2 + ((d) - 1) * (k) + (w))

/* Wall slots per zone, in level order; building.c's wall table follows
 * the same order.  Y(base, k, slot, name, description, d). */
#define BLD_Z1_LEVEL_(Y, d)                                                                  \
    Y(BLD_Z1_BASE, BLD_Z1_K, 0, "zone1.wall_s", "Zone 1 south wall", d)                      \
    Y(BLD_Z1_BASE, BLD_Z1_K, 1, "zone1.wall_n", "Zone 1 north wall", d)                      \
    Y(BLD_Z1_BASE, BLD_Z1_K, 2, "zone1.wall_w", "Zone 1 west wall", d)                       \
    Y(BLD_Z1_BASE, BLD_Z1_K, 3, "zone1.floor", "Zone 1 floor on ground", d)                  \
    Y(BLD_Z1_BASE, BLD_Z1_K, 4, "zone1.roof", "Zone 1 roof", d)                              \
    Y(BLD_Z1_BASE, BLD_Z1_K, 5, "wall_12", "Internal wall zone 1 | zone 2", d)
#define BLD_Z2_LEVEL_(Y, d)                                                                  \
    Y(BLD_Z2_BASE, BLD_Z2_K, 0, "zone2.wall_s", "Zone 2 south wall", d)                      \
    Y(BLD_Z2_BASE, BLD_Z2_K, 1, "zone2.wall_n", "Zone 2 north wall", d)                      \
    Y(BLD_Z2_BASE, BLD_Z2_K, 2, "zone2.floor", "Zone 2 floor on ground", d)                  \
    Y(BLD_Z2_BASE, BLD_Z2_K, 3, "zone2.roof", "Zone 2 roof", d)                              \
    Y(BLD_Z2_BASE, BLD_Z2_K, 4, "wall_23", "Internal wall zone 2 | zone 3", d)
#define BLD_Z3_LEVEL_(Y, d)                                                                  \
    Y(BLD_Z3_BASE, BLD_Z3_K, 0, "zone3.wall_s", "Zone 3 south wall", d)                      \
    Y(BLD_Z3_BASE, BLD_Z3_K, 1, "zone3.wall_n", "Zone 3 north wall", d)                      \
    Y(BLD_Z3_BASE, BLD_Z3_K, 2, "zone3.wall_e", "Zone 3 east wall", d)                       \
    Y(BLD_Z3_BASE, BLD_Z3_K, 3, "zone3.floor", "Zone 3 floor on ground", d)                  \
    Y(BLD_Z3_BASE, BLD_Z3_K, 4, "zone3.roof", "Zone 3 roof", d)

#define BLD_LEVELS_(L, Y) L(Y, 1) L(Y, 2) L(Y, 3) L(Y, 4) L(Y, 5) L(Y, 6) L(Y, 7) L(Y, 8) L(Y, 9)

#define BLD_NODE_ROW_(base, k, w, name, desc, d)                                                        \
    {name ".T[" #d "]", PYCTRL_STATE, BLD_NODE_INDEX(base, k, w, d), "degC", 20.0,                      \
     desc ", cell " #d " of 9 from inside"},
#define BLD_ZONE_ROWS_(n, base, L)                                                                      \
    {"zone" #n ".T_air", PYCTRL_STATE, (base), "degC", 20.0, "Zone " #n " air temperature"},            \
    {"zone" #n ".T_furn", PYCTRL_STATE, (base) + 1, "degC", 20.0, "Zone " #n " furniture temperature"}, \
    BLD_LEVELS_(L, BLD_NODE_ROW_)

/** The building's rows of a model's variable table (states). */
#define BLD_STATE_ROWS                                                                                   \
    BLD_ZONE_ROWS_(1, BLD_Z1_BASE, BLD_Z1_LEVEL_)                                                        \
    BLD_ZONE_ROWS_(2, BLD_Z2_BASE, BLD_Z2_LEVEL_)                                                        \
    BLD_ZONE_ROWS_(3, BLD_Z3_BASE, BLD_Z3_LEVEL_)                                                        \
    {"E_sun", PYCTRL_STATE, BLD_X_E_SUN, "kWh", 0.0, "Solar energy absorbed by walls and roof and transmitted by windows since the start"}, \
    {"E_out", PYCTRL_STATE, BLD_X_E_OUT, "kWh", 0.0, "Heat that left the model since the start: to outdoor air, by ventilation, to the ground (hydronic: also pipe and generator losses to the plant room)"},

/* ---- outputs: X(enum, name, unit, description) ---- */
#define BLD_OUTPUTS(X)                                                                           \
    X(O_T1, "T1", "degC", "Zone 1 air temperature (measurement 1)")                             \
    X(O_T2, "T2", "degC", "Zone 2 air temperature (measurement 2)")                             \
    X(O_T3, "T3", "degC", "Zone 3 air temperature (measurement 3)")                             \
    X(O_T_OUT, "T_out", "degC", "Outdoor dry-bulb temperature")                                 \
    X(O_GHI, "GHI", "W/m2", "Global horizontal irradiance")                                     \
    X(O_DNI, "DNI", "W/m2", "Direct normal irradiance")                                         \
    X(O_DHI, "DHI", "W/m2", "Diffuse horizontal irradiance")                                    \
    X(O_I_SOUTH, "I_south", "W/m2", "Irradiance on the south facade (windows)")                 \
    X(O_Q_SUN_WIN, "Q_sun_win", "W", "Solar gains through the three windows")                   \
    X(O_E_SUN, "E_sun", "kWh", "Solar energy absorbed and transmitted since the start")          \
    X(O_E_OUT, "E_out", "kWh", "Heat lost to outdoor air and ground since the start")           \
    X(O_U_BLD, "U_building", "kWh", "Heat stored in the building, sum of C*T (relative to 0 degC)")

#define BLD_OENUM_(id, name, unit, desc) id,
enum { BLD_OUTPUTS(BLD_OENUM_) BLD_NO };
#define BLD_OUTPUT_ROW_(id, name, unit, desc) {name, PYCTRL_OUTPUT, id, unit, 0.0, desc},
/** The building's rows of a model's variable table (outputs). */
#define BLD_OUTPUT_ROWS BLD_OUTPUTS(BLD_OUTPUT_ROW_)

/** Zone air temperature state indices (for models coupling heat into air). */
#define BLD_X_AIR1 BLD_Z1_BASE
#define BLD_X_AIR2 BLD_Z2_BASE
#define BLD_X_AIR3 BLD_Z3_BASE

/* ---- the equations ---- */

/** What setup() makes: weather and the conductances and capacities
 *  derived from the parameters once, not at every right-hand side call. */
typedef struct bld_data bld_data;

/** The weather string parameter and its description (both models). */
#define BLD_STRING_PARAM "weather"
#define BLD_STRING_PARAM_DESCRIPTION                                                                \
    "EPW (.epw) or Modelica TMY3 (.mos) weather file; empty: the analytic default (weather_* "      \
    "parameters)"

/** Read the weather (path, "" for the default) and precompute; 0 or a message. */
int bld_setup(const double *p, const char *weather_path, bld_data **data, char *err, int err_cap);
void bld_teardown(bld_data *data);

/** Initial building states x[0..BLD_NX-1] at t0 (see building.c). */
void bld_initial_state(const bld_data *d, const double *p, double t0, double *x);

/** Building derivatives dx[0..BLD_NX-1] with q_zone[z] (W) added to zone z's air. */
void bld_derivatives(const bld_data *d, const double *p, double t, const double *x, const double *q_zone,
                     double *dx);

/** Building outputs out[0..BLD_NO-1]. */
void bld_outputs(const bld_data *d, const double *p, double t, const double *x, double *out);

/** Heat stored in the building (kWh, relative to 0 degC). */
double bld_stored_energy(const bld_data *d, const double *x);

#endif /* PYCTRL_MODELS_BUILDING_H */
