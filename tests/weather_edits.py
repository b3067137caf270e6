# SPDX-License-Identifier: BSD-3-Clause
"""Weather files for the tests of the readers' checks: a synthetic year written as .mos or EPW,
and one field of one data row rewritten (a spike, an irradiance past the limit)."""
import datetime as dt

from pyctrl import weather

#: 1-based field (EPW) or column (.mos) of the dry bulb, the global and the direct radiation.
T_COLUMN = {"epw": 7, "mos": 2}
GHI_COLUMN = {"epw": 14, "mos": 9}
DNI_COLUMN = {"epw": 15, "mos": 10}


def synthetic_year(tmp_path, fmt, seed=0, name="year"):
    """A year of pyctrl.weather.synthetic, as .mos (write_mos) or as an hourly EPW written here."""
    w = weather.synthetic(seed=seed)
    path = tmp_path / f"{name}{seed}.{fmt}"
    if fmt == "mos":
        weather.write_mos(path, w)
        return path
    lines = ["LOCATION,Synthetic,,,pyctrl,000000,50.80,4.36,1.0,100.0"] + ["X,header"] * 7
    for t, T, ghi, dni, dhi in zip(w.time, w.T_dry, w.ghi, w.dni, w.dhi):
        end = dt.datetime(2011, 1, 1) + dt.timedelta(seconds=float(t))
        day, hour = (end - dt.timedelta(hours=1)).date(), int((t - 1) // 3600) % 24 + 1
        fields = ["2011", str(day.month), str(day.day), str(hour), "60", "x", f"{T:.1f}", "0", "80", "101325",
                  "0", "0", "300", f"{ghi:.0f}", f"{dni:.0f}", f"{dhi:.0f}"] + ["0"] * 5 + ["3.0"] + ["0"] * 13
        lines.append(",".join(fields))
    path.write_text("\n".join(lines) + "\n", encoding="latin-1")
    return path


def set_field(path, fmt, row, column, value):
    """Write ``value`` into data row ``row`` (0-based; negative from the end), 1-based ``column``
    (EPW field / .mos column); return the file's line number of that row."""
    text = path.read_text(encoding="latin-1").splitlines()
    data = [i for i, line in enumerate(text) if (i >= 8 if fmt == "epw" else line[:1].isdigit())]
    i = data[row]
    sep = "," if fmt == "epw" else "\t"
    fields = text[i].split(sep)
    fields[column - 1] = value
    text[i] = sep.join(fields)
    path.write_text("\n".join(text) + "\n", encoding="latin-1")
    return i + 1
