within PyCtrl.Examples.Neighbourhood;
impure function profilesFile "The profiles.csv of a scenario folder; stops with a line naming what is missing"
  // SPDX-License-Identifier: BSD-3-Clause
  // Checked here, before the MSL's table reader gets the path, so that a
  // missing folder says how to make one instead of only "cannot open".
  extends Modelica.Icons.Function;
  input String scenario "Scenario folder";
  output String fileName "scenario/profiles.csv";
algorithm
  assert(Modelica.Utilities.Strings.length(scenario) > 0,
    "Neighbourhood: the parameter scenario is not set: it names a scenario folder; make one with "
    + "`pyctrl neighborhood scenario --period winter --seed 0 --output DIR` and pass -override=scenario=DIR");
  fileName := scenario + "/profiles.csv";
  assert(Modelica.Utilities.Files.exist(fileName),
    "Neighbourhood: scenario folder " + scenario + " has no profiles.csv; make one with "
    + "`pyctrl neighborhood scenario --period winter --seed 0 --output " + scenario + "`");
annotation (Documentation(info="<html>
<p>Returns <code>scenario + \"/profiles.csv\"</code> after checking that the file exists.</p>
</html>"));
end profilesFile;
