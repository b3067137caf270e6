# SPDX-License-Identifier: BSD-3-Clause
"""Checks of the Modelica package modelica/PyCtrl without a Modelica tool.

- every external "C" call matches a C prototype in pyctrl.h or
  pyctrl_modelica.h, argument for argument (and the checker itself catches a
  change on one side only);
- the library layout (within clauses, package.order, descriptions, no MSL in the core);
- PyCtrl.Examples.HysteresisRoom has the common brief's parameters and
  agrees with the C model "room" of pyctrl-sim (its --describe);
- rumoca, when installed, parses every file and flattens the example, and
  simulates the same plant with a Modelica stand-in for the Python
  controller.
"""
import json
import os
import re
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "modelica" / "PyCtrl"
HEADERS = [ROOT / "csrc" / "include" / "pyctrl.h", PACKAGE / "Resources" / "Include" / "pyctrl_modelica.h"]

EXTERNAL_ANNOTATIONS = {
    "Library": "pyctrl",
    "LibraryDirectory": "modelica://PyCtrl/Resources/Library",
    "IncludeDirectory": "modelica://PyCtrl/Resources/Include",
    "Include": '#include \\"pyctrl_modelica.h\\"',
}

# The HysteresisRoom of the common brief: name -> (default, unit).
BRIEF_ROOM_PARAMETERS = {
    "C_a": (2.0e6, "J/K"),
    "C_w": (2.0e7, "J/K"),
    "R_aw": (0.002, "K/W"),
    "R_ao": (0.02, "K/W"),
    "R_wo": (0.01, "K/W"),
    "Q_h": (3000.0, "W"),
    "T_out_mean": (5.0, "degC"),
    "T_out_amp": (5.0, "K"),
    "t_shift": (32400.0, "s"),
    "T_a_start": (18.0, "degC"),
    "T_w_start": (18.0, "degC"),
}


# ---------------------------------------------------------------------------
# Modelica text helpers


def mask(text):
    """Blank out comments and the contents of string literals, keeping every
    offset, so that regular expressions see only code (an HTML page in a
    Documentation string must not look like a declaration)."""
    out = list(text)
    i, n = 0, len(text)
    while i < n:
        c = text[i]
        if c == '"':
            j = i + 1
            while j < n and text[j] != '"':
                j += 2 if text[j] == "\\" else 1
            for k in range(i + 1, min(j, n)):
                if out[k] != "\n":
                    out[k] = " "
            i = j + 1
        elif text.startswith("//", i):
            j = text.find("\n", i)
            j = n if j < 0 else j
            out[i:j] = " " * (j - i)
            i = j
        elif text.startswith("/*", i):
            j = text.find("*/", i + 2)
            j = n if j < 0 else j + 2
            for k in range(i, j):
                if out[k] != "\n":
                    out[k] = " "
            i = j
        else:
            i += 1
    return "".join(out)


def matching_paren(masked, open_at):
    """Offset of the ')' that closes the '(' at open_at."""
    depth = 0
    for k in range(open_at, len(masked)):
        if masked[k] == "(":
            depth += 1
        elif masked[k] == ")":
            depth -= 1
            if depth == 0:
                return k
    raise ValueError(f"unbalanced parentheses from offset {open_at}")


def split_top(text, sep=","):
    """Split at sep outside parentheses and brackets."""
    parts, depth, start = [], 0, 0
    for k, c in enumerate(text):
        if c in "([{":
            depth += 1
        elif c in ")]}":
            depth -= 1
        elif c == sep and depth == 0:
            parts.append(text[start:k])
            start = k + 1
    parts.append(text[start:])
    return [p.strip() for p in parts if p.strip()]


def mo_files(root):
    return sorted(Path(root).rglob("*.mo"))


def external_object_classes(root):
    """Short and qualified names of the classes that extend ExternalObject."""
    names = set()
    for path in mo_files(root):
        masked = mask(path.read_text())
        for m in re.finditer(r"\bclass\s+(\w+)\b(.*?)\bend\s+\1\s*;", masked, re.S):
            if re.search(r"\bextends\s+ExternalObject\s*;", m.group(2)):
                names.add(m.group(1))
    return names


FUNCTION_RE = re.compile(r"\b(?:(?:impure|pure)\s+)?function\s+(\w+)\b(.*?)\bend\s+\1\s*;", re.S)
COMPONENT_RE = re.compile(
    r"\b(input|output)\s+([A-Za-z_][\w.]*)\s*(\[[^\]]*\])?\s+([A-Za-z_]\w*)\s*(\[[^\]]*\])?")
# On masked text: the language string "C" is blanked to '" "'.
EXTERNAL_RE = re.compile(r'\bexternal\s+"( *)"\s*(?:([A-Za-z_]\w*)\s*=\s*)?([A-Za-z_]\w*)?\s*(\(?)')


def parse_external_functions(root):
    """Every function with an external "C" clause under root.

    Returns dicts: file, function, components {name: (direction, type, dims)},
    result (Modelica name or None), cname, args (list of Modelica argument
    texts), annotation (dict of the external clause's annotation strings).
    A function with external "C" but no explicit call is reported with
    cname None (the default mapping is not allowed here).
    """
    found = []
    for path in mo_files(root):
        text = path.read_text()
        masked = mask(text)
        for f in FUNCTION_RE.finditer(masked):
            body_start = f.start(2)
            body = f.group(2)
            e = EXTERNAL_RE.search(body)
            if not e:
                continue
            language = text[body_start + e.start(1):body_start + e.end(1)]
            components = {}
            for c in COMPONENT_RE.finditer(body):
                dims = (c.group(3) or "") + (c.group(5) or "")
                components[c.group(4)] = (c.group(1), c.group(2).split(".")[-1], dims)
            entry = {"file": path, "function": f.group(1), "components": components,
                     "result": None, "cname": None, "args": [], "annotation": {}}
            entry["language"] = language
            if e.group(3) and e.group(4):
                entry["result"] = e.group(2)
                entry["cname"] = e.group(3)
                open_at = body_start + e.end() - 1
                close_at = matching_paren(masked, open_at)
                entry["args"] = split_top(masked[open_at + 1:close_at])
                rest = masked[close_at + 1:]
                a = re.match(r"\s*annotation\s*\(", rest)
                if a:
                    a_open = close_at + 1 + a.end() - 1
                    a_close = matching_paren(masked, a_open)
                    for item in split_top(masked[a_open + 1:a_close]):
                        key = item.split("=", 1)[0].strip()
                        # the value from the real text at the same offsets
                        offset = masked.index(item, a_open)
                        value = text[offset:offset + len(item)].split("=", 1)[1].strip()
                        entry["annotation"][key] = value[1:-1] if value.startswith('"') else value
            found.append(entry)
    return found


# ---------------------------------------------------------------------------
# C prototype helpers


def parse_c_prototypes(paths):
    """name -> (return type, [parameter types]) for every function declared
    or defined in the headers, types normalised ("const double *")."""
    protos = {}
    for path in paths:
        text = Path(path).read_text()
        text = re.sub(r"/\*.*?\*/", " ", text, flags=re.S)
        text = re.sub(r"//[^\n]*", " ", text)
        text = re.sub(r"^\s*#[^\n]*(\\\n[^\n]*)*", " ", text, flags=re.M)
        for m in re.finditer(r"([A-Za-z_][\w\s\*]*?)\b([A-Za-z_]\w*)\s*\(([^()]*)\)\s*[;{]", text):
            ret, name, params = m.group(1), m.group(2), m.group(3)
            if name in {"if", "while", "for", "switch", "return", "sizeof", "defined"}:
                continue
            ret_words = [w for w in re.findall(r"\w+|\*", ret)
                         if w not in {"static", "inline", "extern", "PYCTRL_API"}]
            if not ret_words:
                continue
            types = []
            if params.strip() not in ("", "void"):
                for p in params.split(","):
                    words = re.findall(r"\w+|\*", p)
                    # the last identifier is the parameter's name
                    if len(words) > 1 and re.match(r"\w+$", words[-1]):
                        words = words[:-1]
                    types.append(normalise_c_type(words))
            protos[name] = (normalise_c_type(ret_words), types)
    return protos


def normalise_c_type(words):
    base = " ".join(w for w in words if w != "*")
    return base + (" " + "*" * words.count("*") if "*" in words else "")


def expected_c_type(direction, mtype, dims, ext_objects, by_value):
    """The C type the Modelica external "C" mapping gives an argument."""
    if mtype in ext_objects:
        if dims:
            raise ValueError("arrays of external objects cannot be passed")
        return "void *"
    scalar = {"Real": "double", "Integer": "int", "Boolean": "int", "String": "const char *"}.get(mtype)
    if scalar is None:
        raise ValueError(f"type {mtype} has no external C mapping here")
    if by_value:
        return scalar
    if dims:
        if mtype == "String":
            return "const char * *" if direction == "input" else "const char * *"
        return ("const " if direction == "input" else "") + scalar + " *"
    if direction == "input":
        return scalar
    # a scalar output passed as an argument goes by pointer
    return scalar + " *"


def check_externals(root, headers):
    """All mismatches between the Modelica external "C" calls under root and
    the C headers, as readable lines; [] when everything agrees."""
    problems = []
    protos = parse_c_prototypes(headers)
    ext_objects = external_object_classes(root)
    functions = parse_external_functions(root)
    if not functions:
        problems.append(f"no external \"C\" functions found under {root}")
    for f in functions:
        where = f"{f['file'].name}: function {f['function']}"
        if f["language"] != "C":
            problems.append(f"{where}: external {f['language']!r}, expected \"C\"")
        if f["cname"] is None:
            problems.append(f"{where}: external \"C\" without an explicit call")
            continue
        for key, value in EXTERNAL_ANNOTATIONS.items():
            if f["annotation"].get(key) != value:
                problems.append(f"{where}: annotation {key}={f['annotation'].get(key)!r}, expected {value!r}")
        if f["cname"] not in protos:
            problems.append(f"{where}: C function {f['cname']} is declared in none of "
                            f"{', '.join(Path(h).name for h in headers)}")
            continue
        c_ret, c_params = protos[f["cname"]]
        if f["result"] is None:
            want_ret = "void"
        else:
            comp = f["components"].get(f["result"])
            if comp is None or comp[0] != "output":
                problems.append(f"{where}: result {f['result']} is not an output of the function")
                continue
            try:
                want_ret = expected_c_type("output", comp[1], comp[2], ext_objects, by_value=True)
            except ValueError as e:
                problems.append(f"{where}: result {f['result']}: {e}")
                continue
        if c_ret != want_ret:
            problems.append(f"{where}: {f['cname']} returns {c_ret!r}, Modelica expects {want_ret!r}")
        want = []
        for arg in f["args"]:
            size = re.fullmatch(r"size\s*\(\s*(\w+)\s*,\s*\d+\s*\)", arg)
            if size:
                if size.group(1) not in f["components"]:
                    problems.append(f"{where}: size() of unknown component {size.group(1)}")
                want.append((arg, "int"))
            elif arg in f["components"]:
                direction, mtype, dims = f["components"][arg]
                try:
                    want.append((arg, expected_c_type(direction, mtype, dims, ext_objects, by_value=False)))
                except ValueError as e:
                    problems.append(f"{where}: argument {arg}: {e}")
                    want.append((arg, "?"))
            else:
                problems.append(f"{where}: argument {arg!r} is neither a component nor size(x, n)")
                want.append((arg, "?"))
        if len(want) != len(c_params):
            problems.append(f"{where}: {f['cname']} takes {len(c_params)} arguments, Modelica passes {len(want)}")
        for k, ((arg, wt), ct) in enumerate(zip(want, c_params)):
            if wt != ct:
                problems.append(f"{where}: argument {k + 1} ({arg}) is {wt!r} in Modelica, {ct!r} in C")
        passed = {a for a in f["args"]} | {f["result"]}
        for name, (direction, _, _) in f["components"].items():
            if name not in passed and not any(re.fullmatch(rf"size\s*\(\s*{name}\s*,\s*\d+\s*\)", a)
                                              for a in f["args"]):
                problems.append(f"{where}: {direction} {name} is not passed to {f['cname']}")
    return problems


# ---------------------------------------------------------------------------
# external "C" <-> headers


def test_external_functions_match_headers():
    problems = check_externals(PACKAGE, HEADERS)
    assert problems == [], "\n".join(problems)


def test_external_functions_are_the_required_ones():
    functions = {(f["file"].name, f["function"]): f for f in parse_external_functions(PACKAGE)}
    assert set(functions) == {("Controller.mo", "constructor"), ("Controller.mo", "destructor"),
                              ("exchange.mo", "exchange")}
    assert functions[("Controller.mo", "constructor")]["cname"] == "PyCtrl_new"
    assert functions[("Controller.mo", "constructor")]["args"] == ["target", "settings", "nu", "ny"]
    assert functions[("Controller.mo", "destructor")]["cname"] == "PyCtrl_free"
    assert functions[("exchange.mo", "exchange")]["args"] == ["ctrl", "t", "u", "size(u, 1)", "y", "ny"]
    assert external_object_classes(PACKAGE) == {"Controller"}
    exchange = (PACKAGE / "exchange.mo").read_text()
    assert re.search(r"^impure function exchange\b", exchange, re.M), "PyCtrl.exchange must be impure"


def test_c_prototype_parser_reads_the_headers():
    protos = parse_c_prototypes(HEADERS)
    assert protos["pyctrl_new"] == ("pyctrl_controller *", ["const char *", "const char *", "int", "int"])
    assert protos["pyctrl_exchange"] == ("int", ["pyctrl_controller *", "double", "const double *", "int",
                                                 "double *", "int"])
    assert protos["PyCtrl_new"] == ("void *", ["const char *", "const char *", "int", "int"])
    assert protos["PyCtrl_exchange"] == ("void", ["void *", "double", "const double *", "int", "double *", "int"])
    assert protos["PyCtrl_free"] == ("void", ["void *"])


def broken_copy(tmp_path, rel, old, new):
    """A copy of the package and headers with one edit on one side."""
    pkg = tmp_path / "PyCtrl"
    shutil.copytree(PACKAGE, pkg, ignore=shutil.ignore_patterns("Library"))
    headers = [tmp_path / "pyctrl.h", tmp_path / "pyctrl_modelica.h"]
    shutil.copy(HEADERS[0], headers[0])
    shutil.copy(HEADERS[1], headers[1])
    target = {"pyctrl_modelica.h": headers[1]}.get(rel, pkg / rel)
    text = target.read_text()
    assert text.count(old) == 1, f"{old!r} not found once in {rel}"
    target.write_text(text.replace(old, new))
    return pkg, headers


BREAKAGES = [
    # C side only
    ("pyctrl_modelica.h", "void *PyCtrl_new(const char *target, const char *settings, int nu, int ny)",
     "void *PyCtrl_new(const char *target, const char *settings, double nu, int ny)", "argument 3 (nu)"),
    ("pyctrl_modelica.h", "const double *u, int nu, double *y, int ny)",
     "double *u, int nu, double *y, int ny)", "argument 3 (u)"),
    ("pyctrl_modelica.h", "const double *u, int nu, double *y, int ny)",
     "const double *u, int nu, const double *y, int ny)", "argument 5 (y)"),
    ("pyctrl_modelica.h", "static inline void PyCtrl_free(void *ctrl)",
     "static inline void PyCtrl_free(void *ctrl, int flags)", "takes 2 arguments"),
    ("pyctrl_modelica.h", "static inline void *PyCtrl_new(", "static inline int PyCtrl_new(", "returns 'int'"),
    ("pyctrl_modelica.h", "static inline void PyCtrl_exchange(", "static inline void PyCtrl_exchange2(",
     "declared in none"),
    # Modelica side only
    ("exchange.mo", "PyCtrl_exchange(ctrl, t, u, size(u, 1), y, ny)",
     "PyCtrl_exchange(ctrl, t, u, y, size(u, 1), ny)", "argument 4"),
    ("exchange.mo", "PyCtrl_exchange(ctrl, t, u, size(u, 1), y, ny)",
     "PyCtrl_exchange(ctrl, t, u, size(u, 1), y)", "takes 6 arguments, Modelica passes 5"),
    ("exchange.mo", "input Integer ny", "input Real ny", "argument 6 (ny)"),
    ("exchange.mo", 'input Real t(unit="s")', 'input Integer t', "argument 2 (t)"),
    ("Controller.mo", "ctrl = PyCtrl_new(target, settings, nu, ny)", "ctrl = PyCtrl_new(target, nu, settings, ny)",
     "argument 2 (nu)"),
    ("Controller.mo", "ctrl = PyCtrl_new(target, settings, nu, ny)", "PyCtrl_new(target, settings, nu, ny)",
     "returns 'void *', Modelica expects 'void'"),
    ("Controller.mo", "  extends ExternalObject;\n", "\n", "argument 1 (ctrl)"),
    ("Controller.mo", 'Library="pyctrl",\n      LibraryDirectory="modelica://PyCtrl/Resources/Library",\n'
     '      IncludeDirectory="modelica://PyCtrl/Resources/Include",\n      Include="#include \\"pyctrl_modelica.h\\"");\n'
     '    annotation (Documentation(info="<html>\n<p>\nCalls',
     'Library="python3",\n      LibraryDirectory="modelica://PyCtrl/Resources/Library",\n'
     '      IncludeDirectory="modelica://PyCtrl/Resources/Include",\n      Include="#include \\"pyctrl_modelica.h\\"");\n'
     '    annotation (Documentation(info="<html>\n<p>\nCalls', "annotation Library='python3'"),
]


@pytest.mark.parametrize("rel,old,new,expect", BREAKAGES, ids=[f"{b[0]}:{b[3]}" for b in BREAKAGES])
def test_checker_catches_one_sided_change(tmp_path, rel, old, new, expect):
    pkg, headers = broken_copy(tmp_path, rel, old, new)
    problems = check_externals(pkg, headers)
    assert problems, f"checker accepted a broken {rel}"
    assert any(expect in p for p in problems), "\n".join(problems)


def test_checker_accepts_unchanged_copy(tmp_path):
    pkg, headers = broken_copy(tmp_path, "exchange.mo", "impure function exchange", "impure function exchange")
    assert check_externals(pkg, headers) == []


# ---------------------------------------------------------------------------
# layout


def class_name_of(path):
    """The class a .mo file defines, by the Modelica file-to-class rule."""
    return path.parent.name if path.name == "package.mo" else path.stem


def test_every_file_starts_with_the_right_within():
    for path in mo_files(PACKAGE):
        first = path.read_text().split("\n", 1)[0]
        rel = path.relative_to(PACKAGE.parent)
        parts = list(rel.parent.parts) if path.name == "package.mo" else list(rel.parent.parts)
        if path.name == "package.mo":
            parts = parts[:-1]
        want = "within " + ".".join(parts) + ";" if parts else "within ;"
        assert first.strip() == want, f"{rel}: first line {first!r}, expected {want!r}"
        masked = mask(path.read_text())
        m = re.search(r"^\s*(?:(?:impure|pure|partial|encapsulated)\s+)*"
                      r"(package|model|block|function|class|connector|record|type)\s+(\w+)",
                      masked.split("\n", 1)[1], re.M)
        assert m and m.group(2) == class_name_of(path), f"{rel}: defines {m and m.group(2)}, not {class_name_of(path)}"


def test_package_order_lists_exactly_the_classes():
    dirs = [p.parent for p in PACKAGE.rglob("package.mo")]
    assert PACKAGE in dirs and len(dirs) >= 3
    for d in dirs:
        order = d / "package.order"
        assert order.is_file(), f"{d.relative_to(PACKAGE.parent)} has no package.order"
        lines = [ln.strip() for ln in order.read_text().splitlines() if ln.strip()]
        assert len(lines) == len(set(lines)), f"{order}: duplicates {lines}"
        classes = {p.stem for p in d.glob("*.mo") if p.name != "package.mo"}
        classes |= {p.name for p in d.iterdir() if p.is_dir() and (p / "package.mo").is_file()}
        assert set(lines) == classes, f"{order}: lists {sorted(lines)}, folder has {sorted(classes)}"


def test_required_classes_exist():
    for rel in ["package.mo", "Controller.mo", "exchange.mo", "UsersGuide.mo", "Blocks/SampledController.mo",
                "Examples/HysteresisRoom.mo", "Resources/Scripts/OpenModelica/HysteresisRoom.mos",
                "Resources/Include/pyctrl_modelica.h"]:
        assert (PACKAGE / rel).is_file(), rel
    # The block's parameters and connectors come from the interface it extends.
    block = (PACKAGE / "Blocks" / "SampledController.mo").read_text()
    assert re.search(r"extends PyCtrl\.Interfaces\.PartialSampledController;", block)
    block += (PACKAGE / "Interfaces" / "PartialSampledController.mo").read_text()
    for decl in [r"parameter String target\b", r"parameter String settings\s*=\s*\"", r"parameter Integer nu\b",
                 r"parameter Integer ny\b", r"parameter Real samplePeriod\(unit=\"s\"",
                 r"parameter Real startTime\(unit=\"s\"\)\s*=\s*0\b", r"\binput Real u\[nu\]",
                 r"\bdiscrete output Real y\[ny\]\(each start=0", r"when sample\(startTime, samplePeriod\) then",
                 r"y = PyCtrl\.exchange\(ctrl, time, u, ny\);", r"\bIcon\("]:
        assert re.search(decl, block), f"SampledController lacks {decl}"


def test_no_modelica_standard_library():
    """The core loads with loadFile() alone: no MSL name in its code.  Only the building
    examples (Examples/ except HysteresisRoom) use the MSL, declared once in package.mo."""
    examples = PACKAGE / "Examples"
    core = [p for p in mo_files(PACKAGE) if examples not in p.parents or p.name == "HysteresisRoom.mo"]
    assert PACKAGE / "Examples" / "HysteresisRoom.mo" in core
    for path in core + [PACKAGE / "Resources/Scripts/OpenModelica/HysteresisRoom.mos"]:
        code = mask(path.read_text())
        if path == PACKAGE / "package.mo":
            # the one uses() of the package, for the examples; nothing else may name the MSL
            assert len(re.findall(r"\buses\s*\(", code)) == 1, "package.mo: expected one uses() annotation"
            assert 'uses(Modelica(version="4.1.0"))' in path.read_text(), "package.mo: uses() is not MSL 4.1.0"
            code = code.replace("uses(Modelica(version=", "")
        assert not re.search(r"\bModelica\.", code), f"{path.name} uses the Modelica Standard Library"
        assert not re.search(r"\buses\s*\(", code), f"{path.name} declares uses()"
        assert "loadModel(" not in code, f"{path.name} loads another library"


def test_descriptions_everywhere():
    """A description string on every class and every component declaration."""
    declarations = 0
    for path in mo_files(PACKAGE):
        masked = mask(path.read_text())
        for m in re.finditer(r"(?m)^\s*(?:(?:impure|pure|partial|encapsulated)\s+)*"
                             r"(?:package|model|block|function|class|connector|record|type)\s+(\w+)\s*(\S)",
                             masked):
            assert m.group(2) == '"', f"{path.name}: class {m.group(1)} has no description string"
        for m in re.finditer(r"(?m)^\s*(?:(?:discrete|parameter|constant|input|output)\s+)*"
                             r"(?:Real|Integer|Boolean|String|[A-Z]\w*(?:\.\w+)+)\s*(?:\[[^\]]*\])?\s+(\w+)\b([^;]*);",
                             masked):
            declarations += 1
            # the description is the last string before ';' outside parentheses
            top = re.sub(r"\((?:[^()]|\((?:[^()]|\([^()]*\))*\))*\)", "", m.group(2))
            assert '"' in top, f"{path.name}: {m.group(1)} has no description string"
    assert declarations >= 30, f"only {declarations} declarations seen: the pattern is broken"


# ---------------------------------------------------------------------------
# HysteresisRoom parameters


def modelica_room_parameters():
    """name -> (default, unit) of the HysteresisRoom parameters, from the source."""
    masked = mask((PACKAGE / "Examples" / "HysteresisRoom.mo").read_text())
    text = (PACKAGE / "Examples" / "HysteresisRoom.mo").read_text()
    params = {}
    for m in re.finditer(r"\bparameter\s+Real\s+(\w+)\s*\(\s*unit\s*=\s*\"\s*\"\s*\)\s*=\s*([-+0-9.eE]+)", masked):
        unit_start = masked.index('"', m.start()) + 1
        unit = text[unit_start:text.index('"', unit_start)]
        params[m.group(1)] = (float(m.group(2)), unit)
    return params


def test_room_parameters_are_the_briefs():
    assert modelica_room_parameters() == BRIEF_ROOM_PARAMETERS


def test_room_uses_the_python_hysteresis_as_specified():
    text = (PACKAGE / "Examples" / "HysteresisRoom.mo").read_text()
    assert 'target="pyctrl.controllers:Hysteresis"' in text
    assert 'settings="{\\"low\\": 20, \\"high\\": 21}"' in text
    assert re.search(r"samplePeriod=900\b", text) and re.search(r"startTime=0\b", text)
    assert "experiment(StartTime=0, StopTime=604800, Tolerance=1e-6, Interval=900)" in text
    masked = mask(text)
    for eq in ["C_a*der(T_a) = (T_w - T_a)/R_aw + (T_out - T_a)/R_ao + Q_h*y;",
               "C_w*der(T_w) = (T_a - T_w)/R_aw + (T_out - T_w)/R_wo;",
               "T_out = T_out_mean + T_out_amp*sin(2*pi*(time - t_shift)/86400);",
               "Q = Q_h*y;", "con.u[1] = T_a;", "y = con.y[1];"]:
        assert eq in masked, f"HysteresisRoom lacks the equation {eq}"
    assert re.search(r"constant Real pi = 3\.14159265358979", masked)
    script = (PACKAGE / "Resources/Scripts/OpenModelica/HysteresisRoom.mos").read_text()
    assert re.search(r'^loadFile\("[^"]*package\.mo"\)', script, re.M)
    assert re.search(r"^simulate\(PyCtrl\.Examples\.HysteresisRoom\b", script, re.M)


def pyctrl_sim_binary():
    path = os.environ.get("PYCTRL_SIM")
    if path:
        return path if os.access(path, os.X_OK) else None
    try:
        import pyctrl
    except ImportError:
        return None
    path = os.path.join(os.path.dirname(pyctrl.__file__), "_lib", "pyctrl-sim")
    return path if os.access(path, os.X_OK) else None


@pytest.fixture(scope="module")
def sim():
    path = pyctrl_sim_binary()
    if path is None:
        pytest.skip("pyctrl-sim is not built: set PYCTRL_SIM to the binary, or pip install the package "
                    "(looked for <pyctrl>/_lib/pyctrl-sim)")
    return path


def test_room_agrees_with_the_c_model(sim):
    out = subprocess.run([sim, "room", "--describe"], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    desc = json.loads(out.stdout)
    variables = {v["name"]: v for v in desc["variables"]}
    c_params = {n: v for n, v in variables.items() if v["causality"] == "parameter"}
    mo_params = modelica_room_parameters()
    assert sorted(c_params) == sorted(mo_params), "parameter names differ between C and Modelica"
    for name, (default, unit) in mo_params.items():
        assert float(c_params[name]["start"]) == pytest.approx(default, rel=1e-15), name
        assert c_params[name]["unit"] == unit, name
        assert c_params[name]["description"], f"C parameter {name} has no description"
    masked = mask((PACKAGE / "Examples" / "HysteresisRoom.mo").read_text())
    for name in ["T_a", "T_w", "T_out", "Q", "y"]:
        assert name in variables, f"C model lacks {name}"
        assert re.search(rf"\bReal {name}\(", masked), f"Modelica model lacks {name}"
    assert desc.get("measurements") == ["T_a"]
    assert desc.get("commands") == ["y"]


# ---------------------------------------------------------------------------
# rumoca

# What rumoca 0.10 cannot do with legitimate Modelica (see the report in
# the commit that added this file): it parses and flattens the package, but
# its DAE stage has no representation for an ExternalObject value.
RUMOCA_EXTERNAL_OBJECT_LIMIT = ("failed in ToDae: unsupported Flat semantic owner `function value type`: "
                                "`PyCtrl.Controller.ctrl` has unsupported type `Controller`")


def test_rumoca_parses_every_file():
    rumoca = pytest.importorskip("rumoca")
    for path in mo_files(PACKAGE):
        diags = rumoca.validate(str(path))
        assert [(d.level, d.message) for d in diags] == [], path.name


def compile_room(rumoca, root):
    try:
        rumoca.Session(roots=[str(root.parent)]).load(str(root / "Examples" / "HysteresisRoom.mo"),
                                                      model="PyCtrl.Examples.HysteresisRoom")
    except rumoca.RumocaError as e:
        return str(e)
    return None


def test_rumoca_flattens_the_example():
    """Name resolution and flattening pass; only the known ExternalObject
    limit of the DAE stage may stop rumoca (if a newer rumoca compiles the
    model fully, even better)."""
    rumoca = pytest.importorskip("rumoca")
    error = compile_room(rumoca, PACKAGE)
    assert error is None or RUMOCA_EXTERNAL_OBJECT_LIMIT in error, error


@pytest.mark.parametrize("rel,old,new,expect", [
    ("Examples/HysteresisRoom.mo", "C_a*der(T_a) = (T_w - T_a)/R_aw + (T_out - T_a)/R_ao + Q_h*y;",
     "C_aa*der(T_a) = (T_w - T_a)/R_aw + (T_out - T_a)/R_ao + Q_h*y;", "unresolved component reference: 'C_aa'"),
    ("Blocks/SampledController.mo", "PyCtrl.exchange(ctrl, time, u, ny)", "PyCtrl.exchange(ctrl, time, u)",
     "input `ny` has no argument"),
])
def test_rumoca_check_would_catch_errors(tmp_path, rel, old, new, expect):
    """The flattening check above is not vacuous: errors before the DAE stage
    are reported instead of the ExternalObject limit."""
    rumoca = pytest.importorskip("rumoca")
    pkg, _ = broken_copy(tmp_path, rel, old, new)
    error = compile_room(rumoca, pkg)
    assert error is not None and expect in error and RUMOCA_EXTERNAL_OBJECT_LIMIT not in error, error


# A pure-Modelica stand-in with SampledController's interface, so rumoca
# can compile and simulate the room's own equations.  (rumoca 0.10 rejects
# `y[1] = ...` in a when-clause and panics on array comprehensions, so it
# assigns the whole one-element array.)
STAND_IN = '''
block StandIn "Modelica hysteresis with the interface of PyCtrl.Blocks.SampledController"
  parameter String target "Unused";
  parameter String settings = "{}" "Unused";
  parameter Integer nu "Number of inputs";
  parameter Integer ny "Number of outputs";
  parameter Real samplePeriod "Sample period";
  parameter Real startTime = 0 "First sample";
  parameter Real low = 20 "Switch on below";
  parameter Real high = 21 "Switch off above";
  input Real u[nu] "Inputs";
  discrete output Real y[ny](each start=0, each fixed=true) "Outputs";
equation
  when sample(startTime, samplePeriod) then
    y = {if u[1] < low then 1.0 else if u[1] > high then 0.0 else pre(y[1])};
  end when;
end StandIn;
'''


@pytest.fixture(scope="module")
def stand_in_run():
    rumoca = pytest.importorskip("rumoca")
    import numpy as np
    src = (PACKAGE / "Examples" / "HysteresisRoom.mo").read_text().split("\n", 1)[1]
    assert src.count("PyCtrl.Blocks.SampledController con(") == 1
    src = src.replace("PyCtrl.Blocks.SampledController con(", "StandIn con(")
    # rumoca resolves the constraining class; the stand-in needs none.
    src = re.sub(r"\) constrainedby PyCtrl\.Interfaces\.PartialSampledController\([^)]*\)", ")", src)
    src = src.replace("replaceable StandIn", "StandIn")
    model = rumoca.Session().loads("package T\n" + STAND_IN + src + "end T;\n", model="T.HysteresisRoom")
    structure = model.structure()
    result = model.simulate(t=(0, 604800), dt=900, config=rumoca.SimConfig(rtol=1e-10, atol=1e-10))
    t = np.asarray(result.time)
    # post-event values at each sample instant: the last row of each time
    # (rumoca puts the post-event row a few ulp after the instant)
    last = np.append(np.diff(t) > 1e-6, True)
    return structure, {n: np.asarray(result[n])[last] for n in ["T_a", "T_w", "T_out", "y"]}, t[last]


def test_rumoca_simulates_the_room_plant(stand_in_run):
    import numpy as np
    structure, r, t = stand_in_run
    assert structure.is_balanced and structure.n_states == 2
    assert np.allclose(t, np.arange(0, 604800 + 1, 900))
    assert r["y"][0] == 1.0  # 18 degC < 20 at t = 0
    on = r["y"][:-1] == 1.0
    # the rule, sample by sample, on the temperatures the controller saw
    expect = np.empty_like(r["y"])
    state = 0.0
    for k, ta in enumerate(r["T_a"]):
        state = 1.0 if ta < 20 else 0.0 if ta > 21 else state
        expect[k] = state
    assert np.array_equal(r["y"], expect)
    assert on.any() and (~on).any()
    assert np.allclose(r["T_out"], 5 + 5 * np.sin(2 * np.pi * (t - 32400) / 86400), atol=1e-9)
    assert 19.0 < r["T_a"][100:].min() and r["T_a"][100:].max() < 22.0


def test_rumoca_room_matches_pyctrl_sim(stand_in_run, sim, tmp_path):
    """The Modelica equations and the C model give the same week."""
    import numpy as np
    _, r, t = stand_in_run
    out = tmp_path / "room.csv"
    run = subprocess.run([sim, "room", "--controller", "native:hysteresis", "--settings",
                          '{"low": 20, "high": 21}', "--period", "900", "--stop-time", "604800",
                          "--rtol", "1e-10", "--output", str(out)], capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    data = np.genfromtxt(out, delimiter=",", names=True)
    assert np.allclose(data["time"], t)
    assert np.array_equal(data["y"], r["y"]), "switching differs"
    for name in ["T_a", "T_w", "T_out"]:
        assert np.allclose(data[name], r[name], atol=1e-5, rtol=0), name
