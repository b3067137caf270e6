# SPDX-License-Identifier: BSD-3-Clause
"""PV production of the dwellings with pvlib: plane of array, cell temperature, inverter.

Every dwelling has the same building-integrated array (south, tilt 34 deg, the reference's
roof), so the AC power is one profile per kWp, scaled by each dwelling's size.  The chain,
evaluated on the hourly weather at mid-hour sun positions:

1. sun position (pvlib SPA) at the middle of each hour, in UTC from the file's time zone;
2. plane-of-array irradiance, Perez transposition with albedo 0.2;
3. reflection loss at the glass: ASHRAE incidence-angle modifier, b0 = 0.05;
4. cell temperature: SAPM model, "insulated_back_glass_polymer" (building-integrated, no
   ventilation behind the modules: the hottest of the SAPM mountings);
5. DC power: PVWatts, gamma = -0.0037 /K (crystalline silicon), 1 kWp at 1000 W/m2 and 25 degC;
6. DC system losses: PVWatts' default 14.08 % (soiling 2, shading 3, mismatch 2, wiring 2,
   connections 0.5, light-induced degradation 1.5, nameplate 1, availability 3 %), the
   usual figure for a roof system that nobody cleans;
7. AC power = 0.95 x DC (the reference's inverter efficiency, constant), clipped at 0.

On the TMYx 2007-2021 Uccle year (global horizontal 1113 kWh/m2) this gives about
1025 kWh/kWp, a little above the reference's 860-1000 range, which was computed for
a dimmer year; the synthetic year gives about 1010.

Size: kWp = annual electricity use / annual AC yield per kWp, rounded to whole 230 Wp
panels (IDEAS' reference panel), at least one panel.
"""
import numpy as np

from .. import _pvlib
from ._weather import HOURS

TILT_DEG = 34.0
AZIMUTH_DEG = 180.0     # south
INVERTER_EFFICIENCY = 0.95
PANEL_KWP = 0.230
GAMMA_PDC = -0.0037
ALBEDO = 0.2
#: PVWatts' default DC losses, pvlib.pvsystem.pvwatts_losses() with its defaults.
SYSTEM_LOSS = 0.1408


def _sun(weather):
    import pandas as pd
    import pvlib

    hours = np.arange(HOURS)
    # Irradiance is a mean over the hour ending at h*3600: the sun of its middle.
    utc = pd.Timestamp("2011-01-01") + pd.to_timedelta(hours * 3600 + 1800 - weather.tz_hours * 3600, unit="s")
    times = pd.DatetimeIndex(utc).tz_localize("UTC")
    sun = pvlib.solarposition.get_solarposition(times, weather.latitude, weather.longitude)
    return times, sun


def hourly(weather, tilt=TILT_DEG, azimuth=AZIMUTH_DEG):
    """Hourly quantities for the year (arrays of 8760, hour means):

    ``poa`` plane-of-array irradiance (W/m2), ``ac_per_kwp`` AC power per kWp (W/kWp),
    ``south_vertical`` global irradiance on a south-facing vertical plane (W/m2, for window
    gains) and ``temp_cell`` (degC).
    """
    import pvlib

    times, sun = _sun(weather)
    zen = sun["apparent_zenith"].to_numpy()
    azi = sun["azimuth"].to_numpy()
    dni_extra = np.asarray(pvlib.irradiance.get_extra_radiation(_pvlib.day_of_year(times)), dtype=float)
    airmass = pvlib.atmosphere.get_relative_airmass(zen)
    # Mid-hour temperature for the hour mean: between the hour's start and end points.
    t_mid = weather.temperature_at(np.arange(HOURS) * 3600.0 + 1800.0)

    def plane(tilt_deg, azimuth_deg):
        irr = pvlib.irradiance.get_total_irradiance(
            tilt_deg, azimuth_deg, zen, azi, weather.dni, weather.ghi, weather.dhi,
            dni_extra=dni_extra, airmass=airmass, albedo=ALBEDO, model="perez")
        aoi = pvlib.irradiance.aoi(tilt_deg, azimuth_deg, zen, azi)
        return {k: np.nan_to_num(np.asarray(v, dtype=float)) for k, v in irr.items()}, np.asarray(aoi)

    roof, aoi = plane(tilt, azimuth)
    iam = pvlib.iam.ashrae(aoi, b=0.05)
    effective = roof["poa_direct"] * iam + roof["poa_diffuse"]
    params = pvlib.temperature.TEMPERATURE_MODEL_PARAMETERS["sapm"]["insulated_back_glass_polymer"]
    temp_cell = pvlib.temperature.sapm_cell(roof["poa_global"], t_mid, weather.wind, **params)
    dc = pvlib.pvsystem.pvwatts_dc(effective, temp_cell, pdc0=1000.0, gamma_pdc=GAMMA_PDC)
    dc = np.asarray(dc, dtype=float) * (1.0 - SYSTEM_LOSS)
    ac = np.clip(INVERTER_EFFICIENCY * dc, 0.0, None)
    south, _ = plane(90.0, 180.0)
    return {"poa": roof["poa_global"], "ac_per_kwp": ac,
            "south_vertical": south["poa_global"], "temp_cell": np.asarray(temp_cell, dtype=float)}


def annual_yield_kwh_per_kwp(ac_per_kwp):
    """kWh per kWp and year from the hourly AC profile (W/kWp, hour means)."""
    return float(np.sum(ac_per_kwp) / 1000.0)


def size_kwp(annual_use_kwh, yield_kwh_per_kwp):
    """PV size covering ``annual_use_kwh`` (array), in whole 230 Wp panels, at least one."""
    panels = np.maximum(np.rint(np.asarray(annual_use_kwh, float) / yield_kwh_per_kwp / PANEL_KWP), 1)
    return panels * PANEL_KWP


def hourly_to_steps(hourly_means, t):
    """Hour means (placed at mid-hour) -> values at times t (s), linear in between.

    Each step [t, t+60) gets the value at its middle, t + 30.  The year is periodic.
    """
    centres = np.arange(-1, HOURS + 1) * 3600.0 + 1800.0
    values = np.concatenate(([hourly_means[-1]], hourly_means, [hourly_means[0]]))
    return np.interp(np.mod(np.asarray(t, float) + 30.0, HOURS * 3600.0), centres, values)
