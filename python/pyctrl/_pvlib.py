# SPDX-License-Identifier: BSD-3-Clause
"""pvlib calls made without the warnings pvlib 0.16 gives under pandas 3.

pvlib turns a DatetimeIndex into days of the year with ``DatetimeIndex.dayofyear``, which pandas 3
deprecates (``Pandas4Warning``: use ``day_of_year``); in a test run that was 144 warnings.  Where
pvlib takes days of the year instead of times (extraterrestrial radiation, Erbs), pyctrl passes
them (:func:`day_of_year`, the same UTC days pvlib computes).  Where it does not (the Linke
turbidity lookup of the Ineichen clear sky), :func:`clearsky_ineichen` filters exactly that
message from pvlib's modules, only around the call: the value it reads is the same under its new
name, so nothing is lost.  Both go when pvlib reads ``day_of_year`` itself.
"""
import contextlib
import warnings

import numpy as np

_DAYOFYEAR = r"DatetimeIndex\.dayofyear is deprecated"


def day_of_year(times):
    """Days of the year (1-366) of a DatetimeIndex, in UTC as pvlib's own conversion takes them."""
    if times.tz is not None:
        times = times.tz_convert("UTC")
    return np.asarray(times.day_of_year)


@contextlib.contextmanager
def _pvlib_dayofyear_quiet():
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=_DAYOFYEAR, category=DeprecationWarning, module=r"pvlib(\.|$)")
        yield


def clearsky_ineichen(location, times, solar_position=None):
    """``location.get_clearsky(times, model="ineichen")`` (its Linke turbidity looked up by pvlib),
    with the extraterrestrial radiation from :func:`day_of_year`."""
    import pvlib

    dni_extra = np.asarray(pvlib.irradiance.get_extra_radiation(day_of_year(times)), dtype=float)
    with _pvlib_dayofyear_quiet():
        return location.get_clearsky(times, model="ineichen", solar_position=solar_position, dni_extra=dni_extra)
