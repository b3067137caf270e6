within PyCtrl.Examples.BaseClasses;
impure function readTMY3Header "Rows and site of a TMY3 .mos weather file: {rows, latitude, longitude, time zone}"
  // SPDX-License-Identifier: BSD-3-Clause
  extends Modelica.Icons.Function;
  // What csrc/models/weather.c takes from the header: the row count of the
  // declaration "double tab1(8760,30)" and fields 7-9 of the "#LOCATION,"
  // line.  The table itself is read by the MSL (CombiTable1D).
  input String fileName "TMY3 .mos file";
  output Real header[4] "Rows, latitude (deg), longitude (deg), time zone (h)";
protected
  constant Integer maxHeaderLines = 500 "Lines read before giving up";
  String line "Current line";
  Boolean eof "End of file reached";
  Integer pos "Position in the line";
  Integer i = 0 "Line number";
  Integer rows "Row count of the declaration";
  Boolean haveRows = false "Declaration found";
  Boolean haveLocation = false "Location found";
  Boolean inData = false "First data row reached";
algorithm
  header := {0, 0, 0, 0};
  while not (haveRows and haveLocation) and not inData and i < maxHeaderLines loop
    i := i + 1;
    (line, eof) := Modelica.Utilities.Streams.readLine(fileName, i);
    if eof then
      break;
    end if;
    if Modelica.Utilities.Strings.find(line, "#LOCATION,") == 1 then
      pos := 1;
      for f in 1:6 loop
        pos := Modelica.Utilities.Strings.find(line, ",", pos) + 1;
        if pos < 2 then
          Modelica.Utilities.Streams.error("weather file " + fileName + " line " + String(i)
            + ": LOCATION has fewer than 9 fields");
        end if;
      end for;
      for f in 2:4 loop
        (header[f], pos) := Modelica.Utilities.Strings.scanReal(line, pos, false,
          "weather file " + fileName + " line " + String(i) + ": LOCATION field " + String(f + 5) + " is not a number");
        pos := pos + 1;
      end for;
      haveLocation := true;
    elseif Modelica.Utilities.Strings.find(line, "double") == 1 then
      pos := Modelica.Utilities.Strings.find(line, "(");
      if pos < 1 then
        Modelica.Utilities.Streams.error("weather file " + fileName + " line " + String(i)
          + ": expected a table declaration like \"double tab1(8760,30)\", got \"" + line + "\"");
      end if;
      (rows, pos) := Modelica.Utilities.Strings.scanInteger(line, pos + 1, true,
        "weather file " + fileName + " line " + String(i) + ": no row count in the table declaration");
      header[1] := rows;
      haveRows := true;
    elseif haveRows and Modelica.Utilities.Strings.find(line, "#") <> 1 then
      inData := true;
    end if;
  end while;
  Modelica.Utilities.Streams.close(fileName);
  if not haveRows then
    Modelica.Utilities.Streams.error("weather file " + fileName
      + ": no table declaration (\"double tab1(rows,cols)\")");
  end if;
  if not haveLocation then
    Modelica.Utilities.Streams.error("weather file " + fileName
      + ": no \"#LOCATION,...\" header line (latitude, longitude, time zone)");
  end if;
  if header[1] < 2 then
    Modelica.Utilities.Streams.error("weather file " + fileName + ": " + String(header[1])
      + " rows declared, need at least 2");
  end if;
annotation (Documentation(info="<html>
<p>
Reads the header of a Modelica Buildings / IDEAS TMY3 <code>.mos</code> file
(<code>#1</code>, <code>double tab1(rows,cols)</code>, comment lines starting with <code>#</code>, one
of them <code>#LOCATION,city,state,country,source,WMO,latitude,longitude,time zone,elevation</code>).
</p>
</html>"));
end readTMY3Header;
