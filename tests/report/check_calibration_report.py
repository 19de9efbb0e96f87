#!/usr/bin/env python3
"""Checks a calibration report (brushlab report calibration) with no brushlab code.

Everything is recomputed from the session file (h5py, numpy, the names
docs/schema.md documents): the yield and the strokes' flags from
/footprints/auto (the bits named by its flag_names), their reasons, the
final footprints' sources and the dwell offsets; per sheet the RMS of the
stored inlier residuals and every corner's residual vector, the detected
corner minus the planned corner mapped by the inverse of the stored
homography (or, with a lens model, the stored vector). The page is read with
html.parser (no script, nothing fetched: every link an anchor on the page,
summary.json or a data: URI), each inline SVG with an XML parser, and each
thumbnail's embedded PNG is decoded far enough to see it is one. Exits 1
with one line per problem.

    check_calibration_report.py --dir REPORT --session SESSION.h5
"""

import argparse
import base64
import html.parser
import json
import math
import re
import struct
import sys
import xml.etree.ElementTree as ET

import h5py
import numpy as np

SVG = "{http://www.w3.org/2000/svg}"
problems = []


def check(condition, message):
    if not condition:
        problems.append(message)


def close(a, b, tol=1e-9):
    if a is None or b is None:
        return a is None and b is None
    return abs(a - b) <= tol * max(1.0, abs(a), abs(b))


def text(value):
    return value.decode() if isinstance(value, bytes) else str(value)


def finite_or_none(x):
    return float(x) if np.isfinite(x) else None


def read_session(path):
    with h5py.File(path, "r") as f:
        plan = f["plan/strokes"][()]
        auto = f["footprints/auto"]
        flags = np.array(auto["flags"])
        names = [text(n) for n in auto["flags"].attrs["flag_names"]]
        reasons = [text(r) for r in auto["flag_reasons"][()]] if "flag_reasons" in auto else [""] * len(flags)
        vertices = np.array(auto["vertices"])
        source = [text(s) for s in f["footprints/final/source"][()]]
        table = auto["strokes"][()] if "strokes" in auto else None
        sheets = {}
        for k in range(len(f["plan/sheets"])):
            key = "calibration/sheets/%d" % k
            if key not in f or "rms_px" not in f[key].attrs:
                continue
            g = f[key]
            sheets[k] = {
                "rms_px": float(g.attrs["rms_px"]),
                "rms_before": float(g.attrs["rms_before_distortion_px"]) if "rms_before_distortion_px" in g.attrs else None,
                "H": np.array(g["sheet_from_image"]),
                "corners": g["corner_residuals"][()],
                "top_view": "top_view" in g,
                "marks": g["mark_residuals"][()] if "mark_residuals" in g else None,
            }
        return plan, flags, names, reasons, vertices, source, table, sheets


class PageParser(html.parser.HTMLParser):
    """Tags, links and the text of each thumbnail's reasons."""

    def __init__(self):
        super().__init__()
        self.tags = []
        self.links = []
        self.ids = set()
        self.figure = None  # stroke of the thumbnail being read
        self.in_li = False
        self.reasons = {}
        self.chips = {}
        self.in_chip = False

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        self.tags.append(tag)
        if "id" in a:
            self.ids.add(a["id"])
        for name in ("href", "src", "xlink:href"):
            if name in a:
                self.links.append((tag, a[name]))
        if tag == "figure" and "thumbnail" in a.get("class", ""):
            self.figure = int(a["data-stroke"])
            self.reasons[self.figure] = []
            self.chips[self.figure] = []
        if tag == "li" and self.figure is not None:
            self.in_li = True
            self.reasons[self.figure].append("")
        if tag == "span" and self.figure is not None and "chip" in a.get("class", ""):
            self.in_chip = True
            self.chips[self.figure].append("")

    def handle_endtag(self, tag):
        if tag == "figure":
            self.figure = None
        if tag == "li":
            self.in_li = False
        if tag == "span":
            self.in_chip = False

    def handle_data(self, data):
        if self.in_li and self.figure is not None:
            self.reasons[self.figure][-1] += data
        if self.in_chip and self.figure is not None:
            self.chips[self.figure][-1] += data


def png_size(data):
    """(width, height) of a PNG file's bytes, None if it is not one."""
    if data[:8] != b"\x89PNG\r\n\x1a\n" or data[12:16] != b"IHDR":
        return None
    return struct.unpack(">II", data[16:24])


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--dir", required=True)
    parser.add_argument("--session", required=True)
    args = parser.parse_args()

    summary = json.load(open(args.dir + "/summary.json"))
    page = open(args.dir + "/index.html", encoding="utf-8").read()
    plan, flags, names, reasons, vertices, source, table, sheets = read_session(args.session)
    # The grid's footprints are the report's strokes; a registration mark
    # (role "registration"; plans made before roles have none) is not one.
    roles = [text(r) for r in plan["role"]] if "role" in plan.dtype.names else ["grid"] * len(flags)
    grid = np.array([r == "grid" for r in roles])
    n = int(grid.sum())

    check(summary["schema"] == "brushlab.calibration_report", "schema")
    found = np.isfinite(vertices[:, 0, 0])
    y = summary["yield"]
    check(y["strokes"] == n, "strokes %s != %d" % (y["strokes"], n))
    check(y["found"] == int((grid & found).sum()), "found %s != %d" % (y["found"], (grid & found).sum()))
    check(y["unflagged"] == int((grid & found & (flags == 0)).sum()), "unflagged")
    check(y["flagged"] == int((grid & found & (flags != 0)).sum()), "flagged")
    check(y["missing"] == int((grid & ~found).sum()), "missing")
    grid_source = [s for s, g in zip(source, grid) if g]
    check(y["corrected"] == grid_source.count("corrected"), "corrected")
    check(y["rejected"] == grid_source.count("rejected"), "rejected")
    for b, name in enumerate(names):
        want = int((((flags >> b) & 1) * grid).sum())
        check(y["per_flag"].get(name) == want, "per_flag %s: %s != %d" % (name, y["per_flag"].get(name), want))

    # Per stroke.
    check(len(summary["strokes"]) == n, "stroke rows")
    check(sorted(row["stroke"] for row in summary["strokes"]) == [i for i in range(len(grid)) if grid[i]],
          "stroke rows are not the plan's grid strokes")
    for row in summary["strokes"]:
        i = row["stroke"]
        want_flags = [name for b, name in enumerate(names) if (int(flags[i]) >> b) & 1]
        check(row["flags"] == want_flags, "stroke %d flags %s != %s" % (i, row["flags"], want_flags))
        want_reasons = [r for r in reasons[i].split("; ") if r]
        check(row["reasons"] == want_reasons, "stroke %d reasons" % i)
        check(row["source"] == source[i], "stroke %d source" % i)
        check(row["found"] == bool(found[i]), "stroke %d found" % i)
        check(row["sheet"] == int(plan["sheet"][i]), "stroke %d sheet" % i)
        check(row["pressure_mm"] == float(plan["pressure_mm"][i]), "stroke %d pressure" % i)
        if table is not None:
            check(close(row["offset_along_mm"], finite_or_none(table["offset_along_mm"][i])), "stroke %d along" % i)
            check(close(row["offset_across_mm"], finite_or_none(table["offset_across_mm"][i])), "stroke %d across" % i)
        calibrated = int(plan["sheet"][i]) in sheets
        wants = calibrated and (int(flags[i]) != 0 or not found[i])
        check(row["thumbnail"] == (wants and sheets[int(plan["sheet"][i])]["top_view"]),
              "stroke %d thumbnail %s" % (i, row["thumbnail"]))

    # Per sheet.
    for s in summary["sheets"]:
        k = s["sheet"]
        check(s["calibrated"] == (k in sheets), "sheet %d calibrated" % k)
        if k not in sheets:
            continue
        stored = sheets[k]
        # The registration marks, as stored, shown as marks (not footprints).
        marks = stored["marks"]
        check(len(s["registration_marks"]) == (0 if marks is None else len(marks)), "sheet %d marks" % k)
        for j, row in enumerate(s["registration_marks"]):
            m = marks[j]
            check(row["stroke"] == int(m["stroke"]) and roles[int(m["stroke"])] == "registration",
                  "sheet %d mark %d: stroke %s is not a registration mark of the plan" % (k, j, row["stroke"]))
            check(row["used"] == bool(m["used"]) and row["why"] == text(m["why"]), "sheet %d mark %d used" % (k, j))
            check(row["found"] == int(m["found"]) and row["profiles"] == int(m["profiles"]),
                  "sheet %d mark %d profiles" % (k, j))
            for name in ("across_mm", "residual_mm"):
                check(close(row[name], finite_or_none(m[name])), "sheet %d mark %d %s" % (k, j, name))
            check(("id=\"registration-marks-sheet%d\"" % k) in page, "sheet %d: no table of its marks" % k)
        c = stored["corners"]
        inlier = c["inlier"] != 0
        check(close(s["rms_px"], stored["rms_px"]), "sheet %d rms %s != %s" % (k, s["rms_px"], stored["rms_px"]))
        rms = math.sqrt(float(np.mean(c["residual_px"][inlier] ** 2)))
        check(close(s["rms_px"], rms, 1e-9), "sheet %d rms %s, the inlier residuals' %s" % (k, s["rms_px"], rms))
        check(s["inlier_corners"] == int(inlier.sum()), "sheet %d inliers" % k)
        check(close(s["max_residual_px"], float(c["residual_px"][inlier].max())), "sheet %d max" % k)
        lens = stored["rms_before"] is not None
        check(s["lens_model"] == lens, "sheet %d lens model" % k)
        check(close(s["rms_before_distortion_px"], stored["rms_before"]), "sheet %d rms before" % k)
        inverse = np.linalg.inv(stored["H"])
        rows = s["corner_residuals"]
        check(len(rows) == len(c), "sheet %d corners" % k)
        for j, row in enumerate(rows):
            if lens:
                dx, dy = float(c["residual_x_px"][j]), float(c["residual_y_px"][j])
                check(close(row["before_distortion_px"], float(c["residual_before_distortion_px"][j])),
                      "sheet %d corner %d before" % (k, j))
            else:
                p = inverse @ np.array([c["sheet_x_mm"][j], c["sheet_y_mm"][j], 1.0])
                dx = float(c["image_x_px"][j] - p[0] / p[2])
                dy = float(c["image_y_px"][j] - p[1] / p[2])
                check(abs(math.hypot(dx, dy) - float(c["residual_px"][j])) < 1e-6,
                      "sheet %d corner %d: |vector| %.9f != residual %.9f" % (k, j, math.hypot(dx, dy), c["residual_px"][j]))
            check(abs(row["dx_px"] - dx) < 1e-6 and abs(row["dy_px"] - dy) < 1e-6,
                  "sheet %d corner %d vector (%s, %s) != (%s, %s)" % (k, j, row["dx_px"], row["dy_px"], dx, dy))
            check(row["marker_id"] == int(c["marker_id"][j]) and row["corner"] == int(c["corner"][j]),
                  "sheet %d corner %d id" % (k, j))

    # The page: nothing fetched, no script.
    p = PageParser()
    p.feed(page)
    for bad in ("script", "iframe", "object", "embed", "link", "img"):
        check(bad not in p.tags, "the page has a <%s>" % bad)
    for tag, link in p.links:
        ok = link.startswith("#") or link.startswith("data:image/png;base64,") or link == "summary.json"
        check(ok, "<%s> links to %s" % (tag, link[:60]))
        if link.startswith("#"):
            check(link[1:] in p.ids, "link %s leads nowhere" % link)
    check("http://" not in page.replace('xmlns="http://www.w3.org/2000/svg"', "") and "https://" not in page,
          "an address on the network in the page")

    # Every inline SVG is well-formed XML; the figures hold what they should.
    figures = re.findall(r"<svg\b.*?</svg>", page, flags=re.S)
    check(len(figures) >= 4, "only %d figures" % len(figures))
    cells = arrows = 0
    images = {}
    for f in figures:
        try:
            root = ET.fromstring(f)
        except ET.ParseError as e:
            problems.append("an SVG figure does not parse: %s" % e)
            continue
        for rect in root.iter(SVG + "rect"):
            if rect.get("class") == "grid-cell":
                cells += 1
                i = int(rect.get("data-stroke"))
                want = "|".join(name for b, name in enumerate(names) if (int(flags[i]) >> b) & 1)
                check(rect.get("data-flags") == want, "grid cell of stroke %d flags %s" % (i, rect.get("data-flags")))
        for g in root.iter(SVG + "g"):
            if g.get("class") == "residual":
                arrows += 1
        title = root.find(SVG + "title")
        for image in root.iter(SVG + "image"):
            images[title.text] = image.get("href")
    check(cells == n, "%d grid cells for %d strokes" % (cells, n))
    corners = sum(len(s["corner_residuals"]) for s in summary["sheets"])
    check(arrows == corners, "%d residual arrows for %d corners" % (arrows, corners))

    # A thumbnail, with its flags and reasons, for every stroke that has one.
    thumbnails = [row for row in summary["strokes"] if row["thumbnail"]]
    check(len(images) == len(thumbnails), "%d embedded images for %d thumbnails" % (len(images), len(thumbnails)))
    for row in thumbnails:
        i = row["stroke"]
        check("stroke-%d" % i in p.ids, "no thumbnail of stroke %d" % i)
        href = images.get("stroke %d" % i)
        size = png_size(base64.b64decode(href.split(",", 1)[1])) if href else None
        check(size is not None and size[0] > 8 and size[1] > 8, "stroke %d: the thumbnail is no PNG" % i)
        check(p.reasons.get(i) == row["reasons"], "stroke %d: the page gives the reasons %s" % (i, p.reasons.get(i)))
        chips = [c.replace(" ", "_") for c in p.chips.get(i, []) if c not in ("corrected", "rejected")]
        check(chips == row["flags"], "stroke %d: the page gives the flags %s" % (i, chips))

    if problems:
        for m in problems:
            print("check_calibration_report: " + m)
        return 1
    print("check_calibration_report: ok (%d strokes, %d corners, %d thumbnails)" % (n, corners, len(thumbnails)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
