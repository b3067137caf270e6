/*
 * zone.c - one dwelling's thermal zone: low-energy and massive, heated by
 * floor heating.  Three states (air, building mass, floor-heating slab):
 *
 *   C_air  der(T_air)  = G_am (T_mass - T_air) + G_as (T_slab - T_air) + UA_air (T_out - T_air)
 *                        + f_sol_air Q_sol + f_int_air Q_int + Q_tank_loss
 *   C_mass der(T_mass) = G_am (T_air - T_mass) + UA_mass (T_out - T_mass)
 *                        + (1 - f_sol_air) Q_sol + (1 - f_int_air) Q_int
 *   C_slab der(T_slab) = G_as (T_air - T_slab) + Q_fh
 *
 *   Q_sol = A_sol I_sol_s (south window, effective aperture), Q_int from the profiles,
 *   Q_tank_loss = the DHW tank's loss (the tank stands inside the heated volume).
 *
 * Also the deficit integral der(D) = max(T_set - T_air, 0)/3600 (K h) and
 * the loss to outdoors der(E) = (UA_air (T_air - T_out) + UA_mass (T_mass - T_out))/3.6e6 (kWh).
 *
 * Heat losses: a low-energy dwelling of 130 m2 heated floor area (the
 * figure the capacities above are per), detached, two storeys of 65 m2
 * (8.06 m x 8.06 m, 2.7 m storeys, 351 m3), windows 20 % of the floor
 * area.  U-values of IDEAS' "EPC label A" constructions
 * (IDEAS.Buildings.Data.Constructions.EPC.LabelA; computed from their
 * layers with EN ISO 6946 surface resistances): outer wall 0.238, flat
 * roof 0.243, ground floor 0.238 W/m2K, glazing 1.03 W/m2K (Ins2Ar2020);
 * window with frame taken as 1.2 W/m2K (assumed).
 *
 *   UA_mass  walls 148 m2 x 0.238 = 35.3, roof 65 m2 x 0.243 = 15.8,
 *            floor 65 m2 on ground = 12.3 (EN ISO 13370: B' = 4.03 m,
 *            d_t = 8.7 m, lambda_ground 2.0 -> 0.190 W/m2K)     = 63.4 W/K
 *   UA_air   windows 26 m2 x 1.2 = 31.2, balanced ventilation 0.5/h with
 *            80 % heat recovery = 11.9, infiltration n50 = 3/h over 20
 *            = 0.15/h = 17.9 (air: 0.34 Wh/m3K)                 = 61.0 W/K
 *
 * 124.4 W/K in all (thermal bridges left out).  With the reference's
 * occupants and the Uccle year this gives a space-heating need of
 * 23-39 kWh/m2.yr per dwelling (csrc/models/neighborhood/README.md has
 * the figures and how they were measured), between the passive-house
 * criterion (15) and the Flemish EPB limit on the net heating need of new
 * dwellings.  The design heat load at -8 degC outdoors, 3.5 kW, is above
 * the heat pump's Q_nom of 2.6 kW (from the reference's P_nom): on cold
 * mornings after the 16 degC set-back the zone recovers slowly.
 *
 * The thermostat (nbh_fh_demand) is proportional with a band of FH_band
 * kelvin centred on the set-point, evaluated at the model's 60 s instants:
 * a heat pump modulates its compressor by steps, not continuously, and a
 * demand held over the minute keeps the ODE smooth between instants.
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
#include "nbh.h"

double nbh_fh_demand(const double *p, double t_air, double t_set)
{
    double f = (t_set + 0.5 * p[P_FH_BAND] - t_air) / p[P_FH_BAND];
    return f < 0.0 ? 0.0 : (f > 1.0 ? 1.0 : f);
}

void nbh_zone_derivatives(const double *p, double t_out, double q_sol, double q_int, double t_set, double q_fh,
                          double q_tank_loss, const double *xd, double *dxd)
{
    const double ta = xd[XD_T_AIR], tm = xd[XD_T_MASS], ts = xd[XD_T_SLAB];
    const double q_am = p[P_G_AM] * (tm - ta);
    const double q_as = p[P_G_AS] * (ts - ta);
    const double loss_air = p[P_UA_AIR] * (ta - t_out);
    const double loss_mass = p[P_UA_MASS] * (tm - t_out);
    const double fs = p[P_F_SOL_AIR], fi = p[P_F_INT_AIR];

    dxd[XD_T_AIR] = (q_am + q_as - loss_air + fs * q_sol + fi * q_int + q_tank_loss) / p[P_C_AIR];
    dxd[XD_T_MASS] = (-q_am - loss_mass + (1.0 - fs) * q_sol + (1.0 - fi) * q_int) / p[P_C_MASS];
    dxd[XD_T_SLAB] = (-q_as + q_fh) / p[P_C_SLAB];
    dxd[XD_DEFICIT] = (t_set > ta ? t_set - ta : 0.0) / 3600.0;
    dxd[XD_E_ZONE_LOSS] = (loss_air + loss_mass) / NBH_J_PER_KWH;
}
