/*
 * weather.h - the weather the building models read: hourly (or any
 * regular step) tables from EnergyPlus EPW or Modelica Buildings/IDEAS
 * TMY3 .mos files, or a built-in analytic default, plus solar position and
 * irradiance on a tilted surface.  Internal to csrc/models (not exported).
 *
 * SPDX-License-Identifier: BSD-3-Clause
 *
 * Time is in seconds from January 1, 00:00 local standard time (the time
 * base of EPW and .mos files and of Buildings' weather reader), so
 * --start-time picks the season.  A table repeats with its own span (a
 * full year for EPW and TMY3 .mos files), so runs may cross New Year.
 *
 * Conventions shared with python/pyctrl/weather.py (tests check both agree):
 *  - Row k of a table is at t_k = t_0 + k*dt.  EPW hour h of day n
 *    (h = 1..24) is at (n-1)*86400 + h*3600; .mos rows carry their time.
 *  - The dry-bulb temperature is an instantaneous value at t_k.
 *  - Radiation values are totals over the step ending at t_k (EPW and
 *    TMY3 define them so), so they are placed at the step's middle,
 *    t_k - dt/2, as Buildings does.
 *  - Between rows: linear interpolation; after the last row the table
 *    wraps to its first (periodic with period n*dt).
 *
 * A file can still be off its own clock: python/pyctrl/weather.py's
 * radiation_timing() compares the clear-day radiation centroid with solar
 * noon and pyctrl.weather.read() warns beyond 15 min.  The Uccle TMYx
 * 2007-2021 files read this way are 30 min early (their hourly means are
 * centred on the stamps); the neighbourhood scenario generator places
 * them so, while this reader (and so the building models and their
 * Modelica twins) keeps the documented convention above for every file.
 */
#ifndef PYCTRL_MODELS_WEATHER_H
#define PYCTRL_MODELS_WEATHER_H

/*
 * Plausibility checks between and beyond single values, made after the
 * range checks by both readers, here and in python/pyctrl/weather.py
 * (SPIKE_K, IRRADIANCE_LIMIT; tests/test_weather_c_spikes.py checks these
 * equal those, so that pyctrl-sim refuses exactly the files pyctrl does):
 *  - a dry bulb more than PYCTRL_WEATHER_SPIKE_K away from both the row
 *    before and the row after, in the same direction, is a spike, not
 *    weather (fronts change the air by up to ~10 K in an hour, but the new
 *    air mass stays); a single jump of any size is accepted, and the wrap
 *    from the last row to the first is not looked at (a typical year joins
 *    different years there);
 *  - an hourly (or coarser) mean GHI or DNI at or above the irradiance
 *    above the atmosphere at perihelion, PYCTRL_WEATHER_IRRADIANCE_LIMIT
 *    (1408 W/m2), is not measured weather; finer tables keep only the range
 *    check's 1500 W/m2, as cloud enhancement lasts seconds to minutes.
 * Plain constant expressions of numbers: the test evaluates them as text.
 */
#define PYCTRL_WEATHER_SPIKE_K 15.0 /* K */
/* pyctrl.weather.SOLAR_CONSTANT: the total solar irradiance measured since
 * 2008 (1360.8 W/m2, Kopp and Lean 2011), not the older 1367 W/m2 that
 * weather.c's analytic default keeps (changing it would change its runs). */
#define PYCTRL_WEATHER_SOLAR_CONSTANT 1361.0 /* W/m2 */
/* 0.983 AU: the Earth-Sun distance at perihelion. */
#define PYCTRL_WEATHER_IRRADIANCE_LIMIT (PYCTRL_WEATHER_SOLAR_CONSTANT / (0.983 * 0.983)) /* W/m2 */

/** Weather at one instant. */
typedef struct pyctrl_weather_point {
    double T_dry; /* dry-bulb temperature, degC */
    double ghi;   /* global horizontal irradiance, W/m2 */
    double dni;   /* direct normal irradiance, W/m2 */
    double dhi;   /* diffuse horizontal irradiance, W/m2 */
} pyctrl_weather_point;

/** Parameters of the analytic default (used when no file is given). */
typedef struct pyctrl_weather_analytic {
    double T_mean;     /* yearly mean temperature, degC */
    double T_year_amp; /* seasonal amplitude, K (coldest on January 15) */
    double T_day_amp;  /* daily amplitude, K (warmest at 15:00) */
    double clearness;  /* 0..1: fraction of clear-sky beam that gets through */
} pyctrl_weather_analytic;

typedef struct pyctrl_weather {
    int n;              /* rows; 0 for the analytic default */
    double t0;          /* time of row 0, s */
    double dt;          /* row spacing, s */
    double *T_dry;      /* n values each, malloc'd in one block */
    double *ghi;
    double *dni;
    double *dhi;
    double latitude;    /* degrees north */
    double longitude;   /* degrees east */
    double time_zone;   /* hours east of UTC of the local standard time */
    pyctrl_weather_analytic analytic;
} pyctrl_weather;

/** Sun position at one instant, as a unit vector (east, north, up). */
typedef struct pyctrl_sun {
    double east;
    double north;
    double up; /* cos(zenith angle); <= 0 at night */
} pyctrl_sun;

/**
 * Read an EPW (.epw) or TMY3 .mos (.mos, or a file starting with "#1")
 * weather file into w.  0 on success; else a message naming the file, the
 * line and the field in err and w left empty.
 */
int pyctrl_weather_read(const char *path, pyctrl_weather *w, char *err, int err_cap);

/** Set w to the analytic default at that site (no allocation). */
void pyctrl_weather_set_analytic(pyctrl_weather *w, double latitude, double longitude, double time_zone,
                                 const pyctrl_weather_analytic *a);

/** Free what pyctrl_weather_read allocated; NULL-safe, leaves w empty. */
void pyctrl_weather_clear(pyctrl_weather *w);

/** Weather at time t (s from January 1, 00:00 local standard time). */
void pyctrl_weather_at(const pyctrl_weather *w, double t, pyctrl_weather_point *out);

/** Sun position at time t for the site (degrees, hours). */
void pyctrl_sun_position(double latitude, double longitude, double time_zone, double t, pyctrl_sun *sun);

/**
 * Total irradiance (W/m2) on a plane of tilt (degrees from horizontal, 90 =
 * vertical) and azimuth (degrees, 0 = facing south, 90 = west, -90 = east,
 * 180 = north): beam on the plane, isotropic sky diffuse and ground
 * reflection with the given albedo.
 */
double pyctrl_surface_irradiance(const pyctrl_sun *sun, const pyctrl_weather_point *wp, double tilt_deg,
                                 double azimuth_deg, double albedo);

#endif /* PYCTRL_MODELS_WEATHER_H */
