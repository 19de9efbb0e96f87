#!/usr/bin/python3
"""Interoperability test: brushlab files read with no brushlab code.

Reads the session and model files that interop_make_files wrote, with h5py
and numpy only (Debian's python3-h5py, python3-numpy) or with h5dump only,
and checks them against docs/schema.md, which this script parses itself (its
markdown tables are the contract other tools rely on), and against the values
listed in expected.json.

  check_files.py --reader h5py|h5dump --dir DIR --schema docs/schema.md
                 [--make-files EXE] [--h5dump H5DUMP]

With --make-files, DIR is emptied and EXE writes the files into it first.
Exit status: 0 when every check passed, 1 when any failed (each mismatch is
printed on its own line), 2 for wrong usage or a broken setup.
"""

import argparse
import datetime
import hashlib
import json
import math
import os
import re
import shutil
import subprocess
import sys

# ---------------------------------------------------------------------------
# Reporting


class Checker:
    def __init__(self, label):
        self.label = label
        self.failures = []
        self.checks = 0

    def fail(self, where, message):
        self.failures.append(f"{where}: {message}")
        print(f"FAIL [{self.label}] {where}: {message}", file=sys.stderr)

    def expect(self, condition, where, message):
        self.checks += 1
        if not condition:
            self.fail(where, message)
        return condition

    def equal(self, actual, expected, where, what):
        self.checks += 1
        if not same_value(actual, expected):
            self.fail(where, f"{what} is {actual!r}, expected {expected!r}")
            return False
        return True


class Tagged:
    """A Checker whose messages say which output they are about."""

    def __init__(self, checker, tag):
        self.checker = checker
        self.tag = tag

    def fail(self, where, message):
        self.checker.fail(f"{where} ({self.tag})", message)

    def expect(self, condition, where, message):
        return self.checker.expect(condition, f"{where} ({self.tag})", message)

    def equal(self, actual, expected, where, what):
        return self.checker.equal(actual, expected, f"{where} ({self.tag})", what)


def same_value(a, b):
    """Equality for JSON-ish values, numbers compared exactly but NaN == NaN
    (JSON null stands for NaN)."""
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(same_value(x, y) for x, y in zip(a, b))
    if a is None or b is None:
        return (a is None or is_nan(a)) and (b is None or is_nan(b))
    if isinstance(a, (int, float)) and isinstance(b, (int, float)) and \
            not isinstance(a, bool) and not isinstance(b, bool):
        if is_nan(a) or is_nan(b):
            return is_nan(a) and is_nan(b)
        return float(a) == float(b)
    return a == b


def is_nan(x):
    try:
        return math.isnan(x)
    except TypeError:
        return False


# ---------------------------------------------------------------------------
# docs/schema.md, read as a document: the entry tables and the field tables.


class Entry:
    def __init__(self, path, attribute, kind, dtype, shape, units, required, meaning):
        self.path = path            # "/plan/strokes", "/plan/sheets/<k>"
        self.attribute = attribute  # attribute name, or None
        self.kind = kind            # group | dataset | table | attribute
        self.dtype = dtype          # float64, int64, string, compound, ... or ""
        self.shape = shape          # ["N", "8", "2"], or None
        self.units = units          # "mm", ... or "" (no units documented)
        self.required = required
        self.meaning = meaning
        self.fields = None          # tables: [(name, dtype, units)]

    def name(self):
        return f"{self.path} @{self.attribute}" if self.attribute else self.path


def split_row(line):
    line = line.strip()
    if not (line.startswith("|") and line.endswith("|")):
        return None
    return [cell.strip() for cell in line[1:-1].split("|")]


def code(cell):
    """`x` -> x; empty stays empty."""
    cell = cell.strip()
    m = re.fullmatch(r"`([^`]*)`", cell)
    if m:
        return m.group(1)
    if cell == "":
        return ""
    raise ValueError(f"expected a `code` cell, got {cell!r}")


def parse_shape(cell):
    if cell == "":
        return None
    m = re.fullmatch(r"\((.*)\)", cell)
    if not m:
        raise ValueError(f"bad shape {cell!r}")
    return [s.strip() for s in m.group(1).split(",") if s.strip() != ""]


def parse_schema(text):
    """Returns {"brushlab.session": [Entry], "brushlab.model": [Entry]}."""
    sections = {}
    current = None
    pending_fields = None  # path of the table whose field rows follow
    lines = text.splitlines()
    i = 0
    while i < len(lines):
        line = lines[i]
        m = re.match(r"^## .*\(`(brushlab\.\w+)`, version (\d+)\)", line)
        if m:
            current = {"entries": [], "version": int(m.group(2))}
            sections[m.group(1)] = current
            i += 1
            continue
        if line.startswith("## "):
            current = None
        m = re.match(r"^Fields of `([^`]+)`", line)
        if m and current is not None:
            pending_fields = m.group(1)
        row = split_row(line)
        if current is not None and row is not None and row[:2] == ["path", "kind"]:
            header = row
            if header[:6] != ["path", "kind", "type", "shape", "units", "required"]:
                raise ValueError(f"unexpected entry table header {header}")
            i += 2  # the header and the --- row
            while i < len(lines) and split_row(lines[i]) is not None:
                cells = split_row(lines[i])
                path_cell = cells[0]
                m2 = re.fullmatch(r"`([^`]+)`(?:\s*@`([^`]+)`)?", path_cell)
                if not m2:
                    raise ValueError(f"bad path cell {path_cell!r}")
                required = cells[5]
                if required not in ("yes", "no"):
                    raise ValueError(f"bad required cell {required!r} in {path_cell}")
                current["entries"].append(Entry(
                    path=m2.group(1), attribute=m2.group(2), kind=cells[1], dtype=cells[2],
                    shape=parse_shape(cells[3]), units=code(cells[4]),
                    required=required == "yes", meaning="|".join(cells[6:])))
                i += 1
            continue
        if current is not None and row is not None and row[:2] == ["field", "type"] \
                and pending_fields is not None:
            if row[:3] != ["field", "type", "units"]:
                raise ValueError(f"unexpected field table header {row}")
            fields = []
            i += 2
            while i < len(lines) and split_row(lines[i]) is not None:
                cells = split_row(lines[i])
                fields.append((code(cells[0]), cells[1], code(cells[2])))
                i += 1
            owners = [e for e in current["entries"]
                      if e.path == pending_fields and e.attribute is None]
            if len(owners) != 1 or owners[0].kind != "table":
                raise ValueError(f"fields listed for {pending_fields}, which is not one table")
            owners[0].fields = fields
            pending_fields = None
            continue
        i += 1
    for kind in ("brushlab.session", "brushlab.model"):
        if kind not in sections or not sections[kind]["entries"]:
            raise ValueError(f"no entry table for {kind}")
        for e in sections[kind]["entries"]:
            if e.kind == "table" and not e.fields:
                raise ValueError(f"{kind}: table {e.path} has no 'Fields of' table")
            if e.kind not in ("group", "dataset", "table", "attribute"):
                raise ValueError(f"{kind}: {e.path}: unknown kind {e.kind!r}")
    return sections


# ---------------------------------------------------------------------------
# A reader-neutral view of a file, so that the schema check runs the same way
# over what h5py sees and over what h5dump prints. Types are normalised to
# the schema's names: float64, float32, int8..uint64 (little-endian; a "be"
# suffix otherwise), "string" (variable-length UTF-8), "string/fixed-ascii",
# "string/vlen-ascii", "string/fixed-utf8", "compound", "other:...".


class View:
    # False for a reader that shows types and shapes but no attribute values
    # (h5dump -H).
    has_values = True

    def kind(self, path):  # "group", "dataset" or None
        raise NotImplementedError

    def children(self, path):
        raise NotImplementedError

    def dataset_type(self, path):
        raise NotImplementedError

    def dataset_shape(self, path):
        raise NotImplementedError

    def fields(self, path):  # [(name, type)]
        raise NotImplementedError

    def attributes(self, path):  # names
        raise NotImplementedError

    def attribute_type(self, path, name):
        raise NotImplementedError

    def attribute_shape(self, path, name):
        raise NotImplementedError

    def attribute_value(self, path, name):  # str, number, or list of them
        raise NotImplementedError

    def walk(self, path="/"):
        """Every group and dataset below `path`, as absolute paths."""
        found = []
        for name in self.children(path):
            child = join(path, name)
            found.append(child)
            if self.kind(child) == "group":
                found.extend(self.walk(child))
        return found


def join(parent, name):
    return "/" + name if parent == "/" else parent + "/" + name


def parent_of(path):
    if path == "/":
        return None
    head = path.rsplit("/", 1)[0]
    return head if head else "/"


NUMBERED = re.compile(r"^(0|[1-9][0-9]*)$")

# Attributes whose documented meaning is a list ("Name of each flag bit");
# every other documented attribute is a single value.
LIST_ATTRIBUTES = {("/footprints/auto/flags", "flag_names")}

ISO_UTC = re.compile(r"^\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d(\.\d+)?Z$")
UUID4122 = re.compile(r"^[0-9a-f]{8}-[0-9a-f]{4}-[1-5][0-9a-f]{3}-[89ab][0-9a-f]{3}-[0-9a-f]{12}$")
SHA256_HEX = re.compile(r"^[0-9a-f]{64}$")


def expand(view, pattern, c, where):
    """Concrete paths of a pattern whose "<k>" components stand for numbered
    children 0, 1, 2, ... that exist."""
    parts = [p for p in pattern.split("/") if p]
    current = ["/"]
    for index, part in enumerate(parts):
        nxt = []
        for prefix in current:
            if part != "<k>":
                nxt.append(join(prefix, part))
                continue
            if view.kind(prefix) != "group":
                continue
            names = view.children(prefix)
            numbers = sorted(int(n) for n in names if NUMBERED.match(n))
            for n in names:
                if not NUMBERED.match(n) and index + 1 == len(parts):
                    c.fail(join(prefix, n), f"{where}: expected numbered children 0, 1, ... here")
            c.expect(numbers == list(range(len(numbers))), prefix,
                     f"numbered children are {numbers}, expected 0..{len(numbers) - 1}")
            nxt.extend(join(prefix, str(n)) for n in numbers)
        current = nxt
    return current


class Symbols:
    def __init__(self, c):
        self.c = c
        self.values = {}

    def bind(self, symbol, value, path, axis):
        if symbol == "*":
            return
        if symbol.isdigit():
            self.c.expect(int(symbol) == value, path,
                          f"dimension {axis} is {value}, documented as {symbol}")
            return
        if symbol not in self.values:
            self.values[symbol] = (value, path)
            return
        bound, origin = self.values[symbol]
        self.c.expect(bound == value, path,
                      f"dimension {axis} is {value}, but {symbol} = {bound} (from {origin})")


def check_type(c, documented, actual, where):
    """The documented type against the stored one. brushlab writes exactly
    the documented type (little-endian, that width); readers may be lenient,
    this test is not."""
    return c.expect(documented == actual, where,
                    f"type is {actual}, documented as {documented}")


def check_against_schema(c, view, entries, fully_populated, tag=""):
    """Presence, kind, type, shape (symbols bound consistently) and units of
    every documented entry. Returns the bound symbols. `tag` names the
    reader's output in messages."""
    c = Tagged(c, tag) if tag else c
    symbols = Symbols(c)
    described = set()
    for e in entries:
        for path in expand(view, e.path, c, e.name()):
            if e.kind != "attribute":
                described.add(path)
            if e.kind == "attribute":
                if view.kind(path) is None:
                    continue  # the object itself is checked by its own entry
                where = f"{path} @{e.attribute}"
                if e.attribute not in view.attributes(path):
                    c.expect(not e.required and not fully_populated, where,
                             "documented attribute is missing" +
                             ("" if e.required else " (optional, but this file has every entry)"))
                    continue
                check_type(c, e.dtype, view.attribute_type(path, e.attribute), where)
                shape = view.attribute_shape(path, e.attribute)
                if (e.path, e.attribute) in LIST_ATTRIBUTES:
                    c.expect(len(shape) == 1, where, f"shape {shape}, expected a list (1-D)")
                else:
                    c.expect(shape == (), where, f"shape {shape}, expected a single value")
                continue

            parent = parent_of(path)
            if parent != "/" and view.kind(parent) is None:
                continue  # "required whenever the parent group exists"
            actual_kind = view.kind(path)
            if actual_kind is None:
                c.expect(not e.required and not fully_populated, path,
                         f"documented {e.kind} is missing" +
                         ("" if e.required else " (optional, but this file has every entry)"))
                continue
            want_kind = "group" if e.kind == "group" else "dataset"
            if not c.expect(actual_kind == want_kind, path,
                            f"is a {actual_kind}, documented as a {e.kind}"):
                continue
            if e.kind == "group":
                continue

            dtype = view.dataset_type(path)
            check_type(c, e.dtype, dtype, path)
            shape = list(view.dataset_shape(path))
            documented = list(e.shape)
            # An image's trailing "*" axis: (H, W) grayscale or (H, W, 3) RGB.
            if len(documented) == 3 and documented[2] == "*" and "CLASS=IMAGE" in e.meaning:
                if len(shape) == 2:
                    documented = documented[:2]
                elif len(shape) == 3:
                    c.expect(shape[2] == 3, path, f"an image has 1 or 3 channels, not {shape[2]}")
            if c.expect(len(shape) == len(documented), path,
                        f"shape {tuple(shape)}, documented as ({', '.join(e.shape)})"):
                for axis, (symbol, size) in enumerate(zip(documented, shape)):
                    symbols.bind(symbol, size, path, axis)

            attributes = view.attributes(path)
            if e.kind == "table":
                check_table(c, view, e, path, attributes)
            elif e.dtype != "string":
                # Every numeric dataset has a string attribute `units`.
                if not c.expect("units" in attributes, path,
                                f"no attribute 'units' (documented: {e.units!r})"):
                    continue
                check_type(c, "string", view.attribute_type(path, "units"), f"{path} @units")
                c.expect(view.attribute_shape(path, "units") == (), f"{path} @units",
                         "expected a single string")
                if view.has_values:
                    c.equal(view.attribute_value(path, "units"), e.units, path, "units")

    # brushlab writes nothing the document does not describe, and every
    # numeric dataset, documented or not, has its `units`.
    for path in view.walk():
        c.expect(path in described, path,
                 f"this {view.kind(path)} is not in the schema document")
        if view.kind(path) == "dataset":
            dtype = view.dataset_type(path)
            if dtype != "compound" and not dtype.startswith("string"):
                c.expect("units" in view.attributes(path), path,
                         "a numeric dataset without a 'units' attribute")
    return symbols.values


def check_table(c, view, e, path, attributes):
    fields = view.fields(path)
    names = [name for name, _ in fields]
    # Documented fields exist with their type, in the documented order.
    positions = []
    for name, dtype, _units in e.fields:
        if not c.expect(name in names, path, f"documented field {name!r} is missing"):
            continue
        positions.append(names.index(name))
        check_type(c, dtype, fields[names.index(name)][1], f"{path} field {name}")
    c.expect(positions == sorted(positions), path,
             f"fields are in the order {names}, documented as {[f[0] for f in e.fields]}")
    # A table has a string-array `units`, one entry per field in field order.
    if not c.expect("units" in attributes, path, "no attribute 'units' (one entry per field)"):
        return
    check_type(c, "string", view.attribute_type(path, "units"), f"{path} @units")
    shape = view.attribute_shape(path, "units")
    c.expect(shape == (len(names),), f"{path} @units",
             f"shape {shape}, expected ({len(names)},): one entry per field")
    if not view.has_values:
        return
    units = view.attribute_value(path, "units")
    if not isinstance(units, list):
        c.fail(path, f"units is {units!r}, expected a list of one string per field")
        return
    if not c.expect(len(units) == len(names), path,
                    f"units has {len(units)} entries for {len(names)} fields"):
        return
    for name, _dtype, documented_units in e.fields:
        if name in names:
            c.equal(units[names.index(name)], documented_units, path, f"units of field {name!r}")


# ---------------------------------------------------------------------------
# The h5py view


def h5py_type(dtype):
    import h5py
    info = h5py.check_string_dtype(dtype)
    if info is not None:
        if info.length is None and info.encoding == "utf-8":
            return "string"
        return "string/" + ("vlen" if info.length is None else "fixed") + "-" + info.encoding
    if dtype.names is not None:
        return "compound"
    if dtype.kind in "fiu":
        name = dtype.name  # float64, int32, uint8, ...
        little = dtype.byteorder == "<" or (dtype.byteorder in "=|" and sys.byteorder == "little")
        return name if little or dtype.itemsize == 1 else name + "be"
    return f"other:{dtype}"


class H5pyView(View):
    def __init__(self, f):
        self.f = f

    def obj(self, path):
        return self.f[path]

    def kind(self, path):
        import h5py
        if path == "/":
            return "group"
        link = self.f.get(path, getlink=True)
        if link is None:
            return None
        o = self.f.get(path)
        if isinstance(o, h5py.Group):
            return "group"
        if isinstance(o, h5py.Dataset):
            return "dataset"
        return "other"

    def children(self, path):
        return list(self.f[path].keys())

    def dataset_type(self, path):
        return h5py_type(self.f[path].dtype)

    def dataset_shape(self, path):
        return self.f[path].shape

    def fields(self, path):
        dt = self.f[path].dtype
        return [(name, h5py_type(dt.fields[name][0])) for name in dt.names]

    def attributes(self, path):
        return list(self.f[path].attrs.keys())

    def attribute_type(self, path, name):
        return h5py_type(self.f[path].attrs.get_id(name).dtype)

    def attribute_shape(self, path, name):
        return self.f[path].attrs.get_id(name).shape

    def attribute_value(self, path, name):
        import numpy as np
        value = self.f[path].attrs[name]
        if isinstance(value, np.ndarray):
            return [v.item() if isinstance(v, np.generic) else v for v in value.tolist()]
        if isinstance(value, np.generic):
            return value.item()
        return value


def check_with_h5py(c, sections, expected, directory):
    import h5py
    import numpy as np

    s_exp = expected["session"]
    m_exp = expected["model"]

    # ---- session ------------------------------------------------------------
    path = os.path.join(directory, s_exp["file"])
    with h5py.File(path, "r") as f:
        view = H5pyView(f)
        bound = check_against_schema(c, view, sections["brushlab.session"]["entries"],
                                     s_exp["fully_populated"])
        for symbol, value in s_exp["symbols"].items():
            c.equal(bound.get(symbol, (None,))[0], value, "session", f"shape symbol {symbol}")

        root = f.attrs
        # Strings are variable-length UTF-8: h5py reads attributes as `str`.
        for name in ("schema", "software_version", "created_utc", "modified_utc",
                     "content_sha256", "session_id", "operator", "brush", "paper", "ink",
                     "notes"):
            c.expect(isinstance(root.get(name), str), f"/ @{name}",
                     f"h5py reads {type(root.get(name)).__name__}, expected str")
        c.equal(root["schema"], "brushlab.session", "/ @schema", "value")
        c.expect(isinstance(root["schema_version"], np.integer), "/ @schema_version",
                 "not an integer")
        c.equal(int(root["schema_version"]), s_exp["schema_version"], "/ @schema_version", "value")
        c.equal(int(root["schema_version"]), sections["brushlab.session"]["version"],
                "/ @schema_version", "value (the version docs/schema.md documents)")
        c.expect(str(root["software_version"]).startswith("brushlab "), "/ @software_version",
                 f"{root['software_version']!r} does not name brushlab")
        check_utc(c, root["created_utc"], "/ @created_utc")
        check_utc(c, root["modified_utc"], "/ @modified_utc")
        c.expect(root["created_utc"] <= root["modified_utc"], "/",
                 "created_utc is later than modified_utc")
        c.expect(UUID4122.match(root["session_id"]) is not None, "/ @session_id",
                 f"{root['session_id']!r} is not an RFC 4122 UUID")
        c.equal(root["session_id"], s_exp["session_id"], "/ @session_id", "value")
        c.expect(SHA256_HEX.match(root["content_sha256"]) is not None, "/ @content_sha256",
                 "not 64 lower-case hex digits")
        c.equal(root["content_sha256"], s_exp["content_sha256"], "/ @content_sha256", "value")
        for name in ("operator", "brush", "paper", "ink", "notes"):
            c.equal(root[name], s_exp[name], f"/ @{name}", "value")

        # The plan.
        c.equal(f["/plan/grid/inclinations_deg"][()].tolist(), s_exp["inclinations_deg"],
                "/plan/grid/inclinations_deg", "values")
        c.equal(f["/plan/grid/pressures_mm"][()].tolist(), s_exp["pressures_mm"],
                "/plan/grid/pressures_mm", "values")
        strokes = f["/plan/strokes"][()]
        n = len(strokes)
        c.equal(strokes["stroke"].tolist(), list(range(n)), "/plan/strokes",
                "field stroke (must be the row index)")
        def field(value):
            # h5py reads a variable-length string field of a compound as bytes.
            if isinstance(value, bytes):
                return value.decode("utf-8")
            return value.item() if isinstance(value, np.generic) else value
        for row in s_exp["strokes"]:
            record = strokes[row["row"]]
            for name, value in row.items():
                if name != "row":
                    c.equal(field(record[name]), value, f"/plan/strokes[{row['row']}]", name)
        # What each row is for; a plan made before roles has grid rows only.
        roles = ([field(x) for x in strokes["role"]] if "role" in strokes.dtype.names
                 else ["grid"] * n)
        c.equal(roles, s_exp["roles"], "/plan/strokes", "field role")
        c.expect(set(roles) <= {"grid", "registration"}, "/plan/strokes",
                 f"roles {sorted(set(roles) - {'grid', 'registration'})} are not documented")
        c.expect("registration" in roles, "/plan/strokes",
                 "no registration marks in a plan made with the default layout")
        grid_rows = [i for i, role in enumerate(roles) if role == "grid"]
        pairs = [(a, b) for a in s_exp["inclinations_deg"] for b in s_exp["pressures_mm"]]
        c.equal([(strokes["inclination_deg"][i].item(), strokes["pressure_mm"][i].item())
                 for i in grid_rows], pairs, "/plan/strokes",
                "(inclination_deg, pressure_mm) of the grid's rows (grid order: inclination major)")
        sheets = f["/plan/sheets"]
        c.equal(len(sheets), len(s_exp["sheets"]), "/plan/sheets", "number of sheets")
        c.expect(set(strokes["sheet"].tolist()) <= set(range(len(sheets))), "/plan/strokes",
                 "a stroke is on a sheet /plan/sheets lacks")
        for k, sheet in enumerate(s_exp["sheets"]):
            g = f[f"/plan/sheets/{k}"]
            c.equal(g.attrs["width_mm"].item(), sheet["width_mm"], g.name, "width_mm")
            c.equal(g.attrs["height_mm"].item(), sheet["height_mm"], g.name, "height_mm")
            markers = g["markers"]
            c.equal(markers.attrs["dictionary"], sheet["dictionary"], markers.name, "dictionary")
            rows = markers[()]
            c.equal(len(rows), len(sheet["markers"]), markers.name, "number of markers")
            for r, marker in zip(rows, sheet["markers"]):
                for name, value in marker.items():
                    c.equal(r[name].item(), value, markers.name, f"marker field {name}")
        layout = f["/plan/layout"]
        for name in layout.attrs:
            c.equal(h5py_type(layout.attrs.get_id(name).dtype), "float64",
                    f"/plan/layout @{name}", "type")
        c.equal(dict((k, v.item()) for k, v in layout.attrs.items()), s_exp["layout"],
                "/plan/layout", "attributes")

        # The raw photo: bytes unchanged, hash as stored.
        p = s_exp["photo"]
        photo = f[f"/photos/{p['index']}"]
        data = photo[()]
        c.equal(data.dtype.name, "uint8", photo.name, "dtype")
        raw = data.tobytes()
        with open(os.path.join(directory, p["original"]), "rb") as original:
            c.expect(raw == original.read(), photo.name,
                     "bytes differ from the original file's")
        c.equal(len(raw), p["size"], photo.name, "number of bytes")
        digest = hashlib.sha256(raw).hexdigest()
        c.equal(digest, photo.attrs["sha256"], photo.name, "sha256 of the bytes (vs @sha256)")
        c.equal(digest, p["sha256"], photo.name, "sha256 of the bytes")
        for name in ("sheet", "file_name", "mime_type"):
            value = photo.attrs[name]
            c.equal(value.item() if isinstance(value, np.generic) else value, p[name],
                    photo.name, name)
        check_utc(c, photo.attrs["imported_utc"], f"{photo.name} @imported_utc")

        # The top view: an HDF5 image, row-major (H, W, 3).
        t = s_exp["top_view"]
        tv = f[f"/calibration/sheets/{t['sheet']}/top_view"]
        c.equal(list(tv.shape), t["shape"], tv.name, "shape")
        c.equal(tv.dtype.name, "uint8", tv.name, "dtype")
        for name, value in (("CLASS", "IMAGE"), ("IMAGE_VERSION", "1.2"),
                            ("IMAGE_SUBCLASS", "IMAGE_TRUECOLOR"),
                            ("INTERLACE_MODE", "INTERLACE_PIXEL")):
            if not c.expect(name in tv.attrs, tv.name, f"no attribute {name}"):
                continue
            info = h5py.check_string_dtype(tv.attrs.get_id(name).dtype)
            c.expect(info is not None and info.length is not None and info.encoding == "ascii",
                     f"{tv.name} @{name}", f"is {info}, documented as fixed-length ASCII")
            stored = tv.attrs[name]
            c.equal(stored.decode("ascii") if isinstance(stored, bytes) else stored, value,
                    f"{tv.name} @{name}", "value")
        c.equal(tv.attrs["px_per_mm"].item(), t["px_per_mm"], tv.name, "px_per_mm")
        pixels = tv[()]
        for sample in t["pixels"]:
            c.equal(pixels[sample["row"], sample["col"]].tolist(), sample["rgb"], tv.name,
                    f"pixel (row {sample['row']}, col {sample['col']})")
        tile = [min(256, d) for d in tv.shape[:2]]
        c.expect(tv.chunks is not None and list(tv.chunks[:2]) == tile, tv.name,
                 f"chunks {tv.chunks}, documented as 256x256 tiles ({tile} for this size)")
        c.equal(tv.compression, "gzip", tv.name, "compression (documented: deflated)")
        c.equal(tv.shuffle, True, tv.name, "shuffle (documented: shuffled)")

        # Footprints: (N, 8, 2) row-major, vertex k at index k-1; NaN = missing.
        for kind in ("auto", "final"):
            fp = s_exp[kind]
            vertices = f[f"/footprints/{kind}/vertices"][()]
            flat = vertices.ravel(order="C")
            c.expect(vertices.flags["C_CONTIGUOUS"], f"/footprints/{kind}/vertices",
                     "not C-ordered as numpy reads it")
            for n_, k_, c_, value in fp["vertices"]:
                c.equal(vertices[n_, k_, c_].item(), value, f"/footprints/{kind}/vertices",
                        f"[{n_}, {k_}, {c_}]")
                c.equal(flat[(n_ * 8 + k_) * 2 + c_].item(), value,
                        f"/footprints/{kind}/vertices", f"flat C-order element of [{n_}, {k_}, {c_}]")
            nan_rows = [i for i in range(len(vertices)) if np.isnan(vertices[i]).all()]
            c.equal(nan_rows, fp["nan_rows"], f"/footprints/{kind}/vertices", "rows of NaN")
            partial = [i for i in range(len(vertices))
                       if np.isnan(vertices[i]).any() and not np.isnan(vertices[i]).all()]
            c.equal(partial, [], f"/footprints/{kind}/vertices", "rows partly NaN")
        a = s_exp["auto"]
        c.equal(f["/footprints/auto/quality"][()].tolist(), a["quality"],
                "/footprints/auto/quality", "values")
        flags = f["/footprints/auto/flags"]
        c.equal(flags[()].tolist(), a["flags"], flags.name, "values")
        names = flags.attrs["flag_names"]
        c.expect(all(isinstance(x, str) for x in names), flags.name,
                 "flag_names do not read as str")
        c.equal(list(names), a["flag_names"], flags.name, "flag_names")
        # String datasets are read with .asstr().
        source = f["/footprints/final/source"].asstr()[()].tolist()
        c.equal(source, s_exp["final"]["source"], "/footprints/final/source", "values")
        documented_sources = {"auto", "corrected", "rejected", "missing"}
        c.expect(set(source) <= documented_sources, "/footprints/final/source",
                 f"values {sorted(set(source) - documented_sources)} are not documented")
        final_vertices = f["/footprints/final/vertices"][()]
        for i, s in enumerate(source):
            has_none = bool(np.isnan(final_vertices[i]).all())
            c.expect(has_none == (s in ("rejected", "missing")), "/footprints/final",
                     f"stroke {i} is '{s}' but its vertices are {'' if has_none else 'not '}NaN")
        session_id = root["session_id"]
        session_sha = root["content_sha256"]

    # ---- model --------------------------------------------------------------
    path = os.path.join(directory, m_exp["file"])
    with h5py.File(path, "r") as f:
        view = H5pyView(f)
        bound = check_against_schema(c, view, sections["brushlab.model"]["entries"],
                                     m_exp["fully_populated"])
        for symbol, value in m_exp["symbols"].items():
            c.equal(bound.get(symbol, (None,))[0], value, "model", f"shape symbol {symbol}")
        root = f.attrs
        for name in ("schema", "software_version", "created_utc", "modified_utc",
                     "content_sha256", "model_id", "brush", "notes"):
            c.expect(isinstance(root.get(name), str), f"/ @{name}",
                     f"h5py reads {type(root.get(name)).__name__}, expected str")
        c.equal(root["schema"], "brushlab.model", "/ @schema", "value")
        c.equal(int(root["schema_version"]), m_exp["schema_version"], "/ @schema_version", "value")
        c.equal(int(root["schema_version"]), sections["brushlab.model"]["version"],
                "/ @schema_version", "value (the version docs/schema.md documents)")
        check_utc(c, root["created_utc"], "/ @created_utc")
        check_utc(c, root["modified_utc"], "/ @modified_utc")
        c.expect(UUID4122.match(root["model_id"]) is not None, "/ @model_id",
                 f"{root['model_id']!r} is not an RFC 4122 UUID")
        c.equal(root["model_id"], m_exp["model_id"], "/ @model_id", "value")
        c.expect(SHA256_HEX.match(root["content_sha256"]) is not None, "/ @content_sha256",
                 "not 64 lower-case hex digits")
        c.equal(root["brush"], m_exp["brush"], "/ @brush", "value")
        c.equal(root["notes"], m_exp["notes"], "/ @notes", "value")

        m = f["/model"]
        for name in ("order_d", "order_theta"):
            c.expect(isinstance(m.attrs[name], np.integer), f"/model @{name}", "not an integer")
            c.equal(int(m.attrs[name]), m_exp[name], f"/model @{name}", "value")
        c.expect(isinstance(m.attrs["basis"], str), "/model @basis", "does not read as str")
        # The documented column order and scaling, as the basis text states them.
        for words in ("i*(order_theta+1)+j", "s = 2*(x - min)/(max - min) - 1"):
            c.expect(words in str(m.attrs["basis"]), "/model @basis",
                     f"{m.attrs['basis']!r} does not state {words!r} as documented")
        od, ot = int(m.attrs["order_d"]), int(m.attrs["order_theta"])
        coefficients = m["coefficients"][()]
        c.equal(coefficients.shape[1], (od + 1) * (ot + 1), "/model/coefficients",
                "columns (P = (order_d+1)*(order_theta+1))")
        for r, col, value in m_exp["coefficients"]:
            c.equal(coefficients[r, col].item(), value, "/model/coefficients", f"[{r}, {col}]")
        coordinates = m["coordinates"].asstr()[()].tolist()
        documented = [f"{axis}{k}_mm" for k in range(1, 9) for axis in "uv"]
        c.equal(coordinates, documented, "/model/coordinates", "names (u1_mm, v1_mm, ..., v8_mm)")
        c.equal(coordinates, m_exp["coordinates"], "/model/coordinates", "names")
        c.equal(m["pressure_range_mm"][()].tolist(), m_exp["pressure_range_mm"],
                "/model/pressure_range_mm", "values")
        c.equal(m["inclination_range_deg"][()].tolist(), m_exp["inclination_range_deg"],
                "/model/inclination_range_deg", "values")

        sessions = f["/training/sessions"][()]
        text = lambda v: v.decode("utf-8") if isinstance(v, bytes) else v
        got = [{"session_id": text(r["session_id"]), "content_sha256": text(r["content_sha256"]),
                "file_name": text(r["file_name"]), "footprints": int(r["footprints"])}
               for r in sessions]
        c.equal(got, m_exp["training"], "/training/sessions", "rows")
        if got:
            c.equal(got[0]["session_id"], session_id, "/training/sessions[0]",
                    "session_id (vs the session file's)")
            c.equal(got[0]["content_sha256"], session_sha, "/training/sessions[0]",
                    "content_sha256 (vs the session file's)")
        fit = f["/fit"]
        c.equal(int(fit.attrs["rank"]), m_exp["rank"], "/fit @rank", "value")
        c.equal(float(fit.attrs["condition_number"]), m_exp["condition_number"],
                "/fit @condition_number", "value")
        c.equal(int(fit.attrs["footprints"]), m_exp["footprints"], "/fit @footprints", "value")
        c.equal(fit["rms_mm"][()].tolist(), m_exp["rms_mm"], "/fit/rms_mm", "values")


def check_utc(c, text, where):
    if not c.expect(isinstance(text, str) and ISO_UTC.match(text) is not None, where,
                    f"{text!r} is not ISO 8601 UTC (YYYY-MM-DDTHH:MM:SSZ)"):
        return
    try:
        datetime.datetime.strptime(text[:19], "%Y-%m-%dT%H:%M:%S")
    except ValueError as e:
        c.fail(where, f"{text!r}: {e}")


# ---------------------------------------------------------------------------
# The h5dump view: the tree `h5dump -A` prints (header and attribute values)


class DumpNode:
    def __init__(self, kind, path):
        self.kind = kind  # group | dataset | attribute
        self.path = path
        self.children = {}   # name -> DumpNode (groups and datasets)
        self.attrs = {}      # name -> DumpNode (attributes)
        self.type_lines = []
        self.space = None    # tuple of dims, () for scalar
        self.data = []       # DATA lines


def run_h5dump(h5dump, args):
    result = subprocess.run([h5dump] + args, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    if result.returncode != 0:
        raise RuntimeError(f"{' '.join([h5dump] + args)} failed ({result.returncode}): "
                           f"{result.stderr.strip()}")
    return result.stdout


def parse_space(line):
    if re.search(r"DATASPACE\s+SCALAR", line):
        return ()
    m = re.search(r"DATASPACE\s+SIMPLE\s*\{\s*\(([^)]*)\)", line)
    if m:
        return tuple(int(x) for x in m.group(1).split(",") if x.strip())
    m = re.search(r"DATASPACE\s+NULL", line)
    if m:
        return None
    raise ValueError(f"cannot read {line.strip()!r}")


def parse_dump(text):
    """Parses the output of `h5dump -H` or `-A` (one file, from the root)
    into a tree of DumpNode."""
    root = None
    stack = []  # [frame kind, node, brace depth]: file, object, datatype, data
    for raw in text.splitlines():
        line = raw.strip()
        if not line:
            continue
        top_kind, top, depth = stack[-1] if stack else (None, None, 0)
        if top_kind == "data":
            if line == "}":
                stack.pop()
            else:
                top.data.append(line)
            continue
        if top_kind == "datatype":
            top.type_lines.append(line)
            depth += line.count("{") - line.count("}")
            if depth <= 0:
                stack.pop()
            else:
                stack[-1][2] = depth
            continue
        m = re.match(r'^(HDF5|GROUP|DATASET|ATTRIBUTE) "(.*)" \{$', line)
        if m:
            what, name = m.groups()
            if what == "HDF5":
                stack.append(["file", None, 0])
                continue
            if what == "GROUP" and root is None:
                root = DumpNode("group", "/")
                stack.append(["object", root, 0])
                continue
            if what == "ATTRIBUTE":
                node = DumpNode("attribute", top.path)
                top.attrs[name] = node
            else:
                node = DumpNode(what.lower(), join(top.path, name))
                top.children[name] = node
            stack.append(["object", node, 0])
            continue
        m = re.match(r"^DATATYPE\s+(.*)$", line)
        if m:
            rest = m.group(1)
            top.type_lines.append(rest)
            if rest.endswith("{"):
                stack.append(["datatype", top, 1])
            continue
        if line.startswith("DATASPACE"):
            top.space = parse_space(line)
            continue
        if line == "DATA {":
            stack.append(["data", top, 0])
            continue
        if line in ("}", "},"):
            stack.pop()
            continue
        # Anything else in a header dump (storage layout, filters) is ignored.
    if root is None:
        raise ValueError("h5dump printed no root group")
    return root


H5T_NAMES = {
    "H5T_IEEE_F64LE": "float64", "H5T_IEEE_F32LE": "float32",
    "H5T_IEEE_F64BE": "float64be", "H5T_IEEE_F32BE": "float32be",
}
for bits in (8, 16, 32, 64):
    for sign, prefix in (("I", "int"), ("U", "uint")):
        H5T_NAMES[f"H5T_STD_{sign}{bits}LE"] = f"{prefix}{bits}"
        H5T_NAMES[f"H5T_STD_{sign}{bits}BE"] = f"{prefix}{bits}" + ("" if bits == 8 else "be")


def dump_type(lines):
    """Normalised type of a DATATYPE block (its lines, first one included)."""
    first = lines[0].rstrip(";").strip()
    if first in H5T_NAMES:
        return H5T_NAMES[first]
    if first.startswith("H5T_STRING"):
        body = " ".join(lines)
        vlen = "STRSIZE H5T_VARIABLE" in body
        utf8 = "H5T_CSET_UTF8" in body
        if vlen and utf8:
            return "string"
        return "string/" + ("vlen" if vlen else "fixed") + "-" + ("utf-8" if utf8 else "ascii")
    if first.startswith("H5T_COMPOUND"):
        return "compound"
    return "other:" + first


def dump_fields(lines):
    """[(name, type)] of an H5T_COMPOUND block."""
    fields = []
    member = []
    depth = 0
    for line in lines[1:]:
        if depth == 0:
            m = re.match(r'^(\S+) "(.*)";$', line)
            if m:
                fields.append((m.group(2), dump_type([m.group(1)])))
                continue
            if line.endswith("{"):
                member = [line]
                depth = 1
            continue
        member.append(line)
        depth += line.count("{") - line.count("}")
        if depth == 0:
            m = re.match(r'^\}\s*"(.*)";$', line)
            if m:
                fields.append((m.group(1), dump_type(member)))
    return fields


def dump_values(data_lines):
    """Values of a DATA block: strings (quoted) or numbers, index prefixes
    "(i):" or "(i,j):" removed."""
    text = " ".join(re.sub(r"^\([0-9,]+\):\s*", "", l) for l in data_lines)
    if '"' in text:
        return re.findall(r'"((?:[^"\\]|\\.)*)"', text)
    values = []
    for token in text.replace(",", " ").split():
        values.append(float(token) if token not in ("nan", "-nan") else float("nan"))
    return values


class DumpView(View):
    def __init__(self, root, has_values):
        self.root = root
        self.has_values = has_values

    def node(self, path):
        if path == "/":
            return self.root
        n = self.root
        for part in [p for p in path.split("/") if p]:
            n = n.children.get(part)
            if n is None:
                return None
        return n

    def kind(self, path):
        n = self.node(path)
        return None if n is None else n.kind

    def children(self, path):
        return list(self.node(path).children)

    def dataset_type(self, path):
        return dump_type(self.node(path).type_lines)

    def dataset_shape(self, path):
        return self.node(path).space

    def fields(self, path):
        return dump_fields(self.node(path).type_lines)

    def attributes(self, path):
        return list(self.node(path).attrs)

    def attribute_type(self, path, name):
        return dump_type(self.node(path).attrs[name].type_lines)

    def attribute_shape(self, path, name):
        return self.node(path).attrs[name].space

    def attribute_value(self, path, name):
        a = self.node(path).attrs[name]
        values = dump_values(a.data)
        if a.space == ():
            return values[0] if values else None
        return values


def dump_subset(h5dump, path, dataset, start, count=None):
    """Values h5dump prints for a hyperslab at `start` (row-major within it):
    checks that h5dump's indices are the ones numpy uses."""
    count = count or [1] * len(start)
    out = run_h5dump(h5dump, ["-m", "%.17g", "-d", dataset, "-s", ",".join(map(str, start)),
                              "-c", ",".join(map(str, count)), path])
    block = out[out.index("SUBSET {"):]
    block = block[block.index("DATA {") + len("DATA {"):]
    block = block[:block.index("}")]
    lines = [l.strip() for l in block.splitlines() if l.strip()]
    first = "(" + ",".join(map(str, start)) + "):"
    if not lines or not lines[0].startswith(first):
        raise RuntimeError(f"h5dump shows no element {first} of {dataset}:\n{out}")
    return dump_values(lines)


def check_with_h5dump(c, sections, expected, directory, h5dump):
    s_exp = expected["session"]
    m_exp = expected["model"]
    tmp = os.path.join(directory, "h5dump-photo.bin")

    for kind, exp in (("brushlab.session", s_exp), ("brushlab.model", m_exp)):
        path = os.path.join(directory, exp["file"])
        header = parse_dump(run_h5dump(h5dump, ["-H", path]))
        with_attrs = parse_dump(run_h5dump(h5dump, ["-A", path]))
        # The structure from -H, the attribute values from -A.
        view = DumpView(header, has_values=False)
        bound = check_against_schema(c, view, sections[kind]["entries"], exp["fully_populated"],
                                     "h5dump -H")
        for symbol, value in exp["symbols"].items():
            c.equal(bound.get(symbol, (None,))[0], value, kind, f"shape symbol {symbol}")
        values = DumpView(with_attrs, has_values=True)
        # The units (and every other attribute) -A prints agree with -H.
        check_against_schema(c, values, sections[kind]["entries"], exp["fully_populated"],
                             "h5dump -A")
        c.equal(values.attribute_value("/", "schema"), kind, "/ @schema", "value (h5dump -A)")
        c.equal(values.attribute_value("/", "schema_version"), float(exp["schema_version"]),
                "/ @schema_version", "value (h5dump -A)")
        id_name = "session_id" if kind == "brushlab.session" else "model_id"
        c.equal(values.attribute_value("/", id_name), exp[id_name], f"/ @{id_name}",
                "value (h5dump -A)")
        check_utc(c, values.attribute_value("/", "created_utc"), "/ @created_utc (h5dump -A)")

        if kind == "brushlab.session":
            tv = f"/calibration/sheets/{s_exp['top_view']['sheet']}/top_view"
            for name, value in (("CLASS", "IMAGE"), ("IMAGE_SUBCLASS", "IMAGE_TRUECOLOR"),
                                ("IMAGE_VERSION", "1.2"), ("INTERLACE_MODE", "INTERLACE_PIXEL")):
                c.equal(values.attribute_type(tv, name) if name in values.attributes(tv) else None,
                        "string/fixed-ascii", f"{tv} @{name}", "type (h5dump -A)")
                if name in values.attributes(tv):
                    c.equal(values.attribute_value(tv, name), value, f"{tv} @{name}",
                            "value (h5dump -A)")
            c.equal(values.attribute_value("/footprints/auto/flags", "flag_names"),
                    s_exp["auto"]["flag_names"], "/footprints/auto/flags @flag_names",
                    "value (h5dump -A)")

    # /plan/strokes, data as h5dump prints it: one record per row.
    session = os.path.join(directory, s_exp["file"])
    out = run_h5dump(h5dump, ["-m", "%.17g", "-d", "/plan/strokes", session])
    c.expect(all(f'"{name}";' in out for name, _, _ in
                 next(e for e in sections["brushlab.session"]["entries"]
                      if e.path == "/plan/strokes").fields),
             "/plan/strokes", "h5dump -d does not show every documented field")
    records = parse_records(out)
    n = s_exp["symbols"]["N"]
    c.equal(sorted(records), list(range(n)), "/plan/strokes", "record indices h5dump prints")
    field_names = [name for name, _ in DumpView(parse_dump(
        run_h5dump(h5dump, ["-H", session])), False).fields("/plan/strokes")]
    for row in s_exp["strokes"]:
        got = dict(zip(field_names, records.get(row["row"], [])))
        for name, value in row.items():
            if name != "row":
                c.equal(got.get(name), value if isinstance(value, str) else float(value),
                        f"/plan/strokes({row['row']}) (h5dump)", name)
    if "role" in field_names:
        at = field_names.index("role")
        c.equal([records.get(i, [None] * (at + 1))[at] for i in range(n)], s_exp["roles"],
                "/plan/strokes (h5dump)", "field role")

    # Row-major: h5dump's index (n, k, c) is numpy's [n, k, c].
    for kind in ("auto", "final"):
        for n_, k_, c_, value in s_exp[kind]["vertices"]:
            got = dump_subset(h5dump, session, f"/footprints/{kind}/vertices", [n_, k_, c_])
            c.equal(got, [value], f"/footprints/{kind}/vertices ({n_},{k_},{c_}) (h5dump)", "value")
    t = s_exp["top_view"]
    for sample in t["pixels"]:
        got = dump_subset(h5dump, session, f"/calibration/sheets/{t['sheet']}/top_view",
                          [sample["row"], sample["col"], 0], [1, 1, 3])
        c.equal(got, [float(v) for v in sample["rgb"]], f"top_view ({sample['row']},"
                f"{sample['col']}) (h5dump)", "pixel")
    out = run_h5dump(h5dump, ["-d", "/footprints/final/source", session])
    data = out[out.index("DATA {"):]
    data = data[:data.index("}")]
    c.equal(re.findall(r'"([^"]*)"', data), s_exp["final"]["source"],
            "/footprints/final/source (h5dump)", "values")

    # The photo's bytes, exported by h5dump as raw binary.
    p = s_exp["photo"]
    if os.path.exists(tmp):
        os.remove(tmp)
    run_h5dump(h5dump, ["-d", f"/photos/{p['index']}", "-b", "LE", "-o", tmp, session])
    with open(tmp, "rb") as exported, open(os.path.join(directory, p["original"]), "rb") as orig:
        raw = exported.read()
        c.expect(raw == orig.read(), f"/photos/{p['index']} (h5dump -b)",
                 "bytes differ from the original file's")
    c.equal(hashlib.sha256(raw).hexdigest(), p["sha256"], f"/photos/{p['index']} (h5dump -b)",
            "sha256")

    # The model's coefficients, row r column j as h5dump indexes them.
    model = os.path.join(directory, m_exp["file"])
    for r, col, value in m_exp["coefficients"]:
        got = dump_subset(h5dump, model, "/model/coefficients", [r, col])
        c.equal(got, [value], f"/model/coefficients ({r},{col}) (h5dump)", "value")
    out = run_h5dump(h5dump, ["-d", "/model/coordinates", model])
    c.equal(re.findall(r'"([^"]*)"', out[out.index("DATA {"):]), m_exp["coordinates"],
            "/model/coordinates (h5dump)", "values")


def parse_records(out):
    """{row: [values]} from the DATA of a compound dataset h5dump printed."""
    data = out[out.index("DATA {"):]
    records = {}
    current = None
    for line in data.splitlines()[1:]:
        line = line.strip()
        m = re.match(r"^\((\d+)\): \{$", line)
        if m:
            current = int(m.group(1))
            records[current] = []
            continue
        if line in ("}", "},"):
            if current is None:
                break
            current = None
            continue
        if current is not None:
            token = line.rstrip(",")
            records[current].append(token.strip('"') if token.startswith('"') else float(token))
    return records


# ---------------------------------------------------------------------------


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--reader", choices=("h5py", "h5dump"), required=True)
    parser.add_argument("--dir", required=True, help="folder holding the files")
    parser.add_argument("--schema", required=True, help="docs/schema.md")
    parser.add_argument("--make-files", help="interop_make_files: write the files first")
    parser.add_argument("--h5dump", default="h5dump")
    args = parser.parse_args()

    if args.make_files:
        shutil.rmtree(args.dir, ignore_errors=True)
        os.makedirs(args.dir)
        result = subprocess.run([args.make_files, args.dir])
        if result.returncode != 0:
            print(f"FAIL: {args.make_files} {args.dir} exited with {result.returncode}",
                  file=sys.stderr)
            return 1

    with open(args.schema, encoding="utf-8") as f:
        sections = parse_schema(f.read())
    with open(os.path.join(args.dir, "expected.json"), encoding="utf-8") as f:
        expected = json.load(f)

    c = Checker(args.reader)
    try:
        if args.reader == "h5py":
            check_with_h5py(c, sections, expected, args.dir)
        else:
            check_with_h5dump(c, sections, expected, args.dir, args.h5dump)
    except Exception as e:  # a reader that cannot even get there is a failure too
        import traceback
        traceback.print_exc()
        c.fail("check", f"stopped by {type(e).__name__}: {e}")

    entries = sum(len(s["entries"]) for s in sections.values())
    if c.failures:
        print(f"interop ({args.reader}): {len(c.failures)} of {c.checks} checks FAILED "
              f"against {args.schema} ({entries} documented entries)", file=sys.stderr)
        return 1
    print(f"interop ({args.reader}): all {c.checks} checks passed against {args.schema} "
          f"({entries} documented entries)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
