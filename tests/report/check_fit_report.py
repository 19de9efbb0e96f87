#!/usr/bin/env python3
"""Checks a fit-error report (brushlab report fit) with no brushlab code.

Everything is recomputed independently: the measured vertices and (d, θ)
from the session files (h5py), the predictions and their standard errors
from the model file's coefficients, scaling and covariance (numpy, the
basis as docs/schema.md documents it), the error figures of summary.json
from residuals.csv (numpy.percentile), and the page's structure with
html.parser (no script, no external resource) and each inline SVG with an
XML parser. Exits 1 with one line per problem.

    check_fit_report.py --dir REPORT --model MODEL.h5 --sessions A.h5 B.h5
"""

import argparse
import csv
import html.parser
import json
import math
import sys
import xml.etree.ElementTree as ET

import h5py
import numpy as np

SVG = "{http://www.w3.org/2000/svg}"
problems = []


def check(condition, message):
    if not condition:
        problems.append(message)


def close(a, b, rel=1e-9, abs_=1e-12):
    if a is None or b is None:
        return a is None and b is None
    return abs(a - b) <= max(abs_, rel * max(abs(a), abs(b)))


def read_model(path):
    with h5py.File(path, "r") as f:
        m = f["model"]
        return {
            "id": f.attrs["model_id"].decode() if isinstance(f.attrs["model_id"], bytes) else str(f.attrs["model_id"]),
            "order_d": int(m.attrs["order_d"]),
            "order_theta": int(m.attrs["order_theta"]),
            "a": np.array(m["coefficients"]),
            "d_range": np.array(m["pressure_range_mm"]),
            "t_range": np.array(m["inclination_range_deg"]),
            "cov": np.array(f["fit/covariance_unscaled"]) if "fit/covariance_unscaled" in f else None,
            "sigma": np.array(f["fit/sigma_mm"]) if "fit/sigma_mm" in f else None,
            "outliers": [(str(r["session_id"].decode() if isinstance(r["session_id"], bytes) else r["session_id"]), int(r["stroke"]))
                         for r in f["fit/outliers"][()]] if "fit/outliers" in f else [],
        }


def basis(model, d, t):
    def scale(x, r):
        return 2.0 * (x - r[0]) / (r[1] - r[0]) - 1.0 if r[1] > r[0] else 0.0 * x
    sd, st = scale(d, model["d_range"]), scale(t, model["t_range"])
    cols = []
    for i in range(model["order_d"] + 1):
        for j in range(model["order_theta"] + 1):
            cols.append(sd ** i * st ** j)
    return np.stack(cols, axis=-1)


def read_session(path):
    with h5py.File(path, "r") as f:
        sid = f.attrs["session_id"]
        sid = sid.decode() if isinstance(sid, bytes) else str(sid)
        strokes = f["plan/strokes"][()]
        vertices = np.array(f["footprints/final/vertices"])
        source = [s.decode() if isinstance(s, bytes) else str(s) for s in f["footprints/final/source"][()]]
        # A registration mark (role "registration"; plans made before roles
        # have none) is no footprint of the model: counted as not usable.
        if "role" in strokes.dtype.names:
            roles = [r.decode() if isinstance(r, bytes) else str(r) for r in strokes["role"]]
            source = [s if r == "grid" else "registration mark" for s, r in zip(source, roles)]
        return sid, strokes["pressure_mm"], strokes["inclination_deg"], vertices, source


class PageParser(html.parser.HTMLParser):
    def __init__(self):
        super().__init__()
        self.tags = []
        self.ids = {}
        self.svg_depth = 0

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        self.tags.append((tag, a))
        if "id" in a:
            check(a["id"] not in self.ids, "duplicate id " + a["id"])
            self.ids[a["id"]] = a


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--dir", required=True)
    parser.add_argument("--model", required=True)
    parser.add_argument("--sessions", nargs="+", required=True)
    args = parser.parse_args()

    summary = json.load(open(args.dir + "/summary.json"))
    model = read_model(args.model)
    sessions = {}
    for path in args.sessions:
        sid, d, t, v, source = read_session(path)
        sessions[sid] = (d, t, v, source)

    # --- residuals.csv against the files -----------------------------------
    rows = list(csv.DictReader(open(args.dir + "/residuals.csv", newline="")))
    check(len(rows) == 8 * summary["data"]["footprints"], "residuals.csv: %d rows for %d footprints"
          % (len(rows), summary["data"]["footprints"]))
    used = sum(sum(1 for s in sessions[k][3] if s in ("auto", "corrected")) for k in sessions)
    check(summary["data"]["footprints"] == used,
          "summary: %d footprints, the sessions hold %d usable" % (summary["data"]["footprints"], used))
    fields = ["measured_u_mm", "measured_v_mm", "predicted_u_mm", "predicted_v_mm", "residual_u_mm",
              "residual_v_mm", "residual_mm", "se_u_mm", "se_v_mm"]
    x = np.array([[float(r[f]) for f in fields] for r in rows]).reshape(-1, 8, len(fields))
    d = np.array([float(r["pressure_mm"]) for r in rows[::8]])
    t = np.array([float(r["inclination_deg"]) for r in rows[::8]])
    phi = basis(model, d, t)
    predicted = phi @ model["a"].T  # (N, 16)
    measured = np.zeros_like(predicted)
    outlier_rows = set()
    for k, r in enumerate(rows[::8]):
        sid, stroke = r["session_id"], int(r["stroke"])
        sd, st, sv, source = sessions[sid]
        check(source[stroke] in ("auto", "corrected"), "row for a %s footprint" % source[stroke])
        check(float(sd[stroke]) == d[k] and float(st[stroke]) == t[k],
              "stroke %d: (d, θ) differs from the plan" % stroke)
        measured[k] = sv[stroke].reshape(16)
        if r["outlier"] == "1":
            outlier_rows.add((sid, stroke))
        for v in range(8):
            check(rows[8 * k + v]["vertex"] == str(v + 1), "vertex order")
            check(rows[8 * k + v]["stroke"] == r["stroke"], "stroke per footprint")
    got_measured = x[:, :, 0:2].reshape(-1, 16)
    got_predicted = x[:, :, 2:4].reshape(-1, 16)
    got_residual = x[:, :, 4:6].reshape(-1, 16)
    check(np.allclose(got_measured, measured, rtol=0, atol=1e-9), "measured vertices differ from the sessions")
    check(np.allclose(got_predicted, predicted, rtol=0, atol=1e-8),
          "predictions differ from the model's polynomial by %g mm" % np.abs(got_predicted - predicted).max())
    check(np.allclose(got_residual, measured - predicted, rtol=0, atol=1e-8), "residual != measured - predicted")
    check(np.allclose(x[:, :, 6], np.hypot(x[:, :, 4], x[:, :, 5]), rtol=1e-9, atol=1e-12), "residual_mm")
    if model["cov"] is not None:
        leverage = np.einsum("ni,ij,nj->n", phi, model["cov"], phi)
        se = np.sqrt(np.maximum(leverage, 0))[:, None] * model["sigma"][None, :]
        got_se = x[:, :, 7:9].reshape(-1, 16)
        check(np.allclose(got_se, se, rtol=1e-7, atol=1e-12), "standard errors differ from sigma sqrt(phi' C phi)")
    check(outlier_rows == set(model["outliers"]),
          "outlier flags %s, model lists %s" % (sorted(outlier_rows), sorted(model["outliers"])))
    in_range = ((d >= model["d_range"][0]) & (d <= model["d_range"][1]) &
                (t >= model["t_range"][0]) & (t <= model["t_range"][1]))
    got_oor = np.array([r["out_of_range"] == "1" for r in rows[::8]])
    check((got_oor == ~in_range).all(), "out_of_range flags")
    check(summary["data"]["out_of_range"] == int((~in_range).sum()), "summary out_of_range")

    # --- summary.json figures from residuals.csv ----------------------------
    r16 = got_residual
    check(close(summary["errors"]["total_rms_mm"], math.sqrt(np.mean(r16 ** 2))), "total RMS")
    for c, entry in enumerate(summary["errors"]["coordinates"]):
        a = np.abs(r16[:, c])
        check(close(entry["rms_mm"], math.sqrt(np.mean(a ** 2))), entry["name"] + " RMS")
        check(close(entry["max_mm"], a.max()), entry["name"] + " max")
        check(close(entry["p95_mm"], np.percentile(a, 95)), entry["name"] + " p95")
    dist = x[:, :, 6]
    for v, entry in enumerate(summary["errors"]["vertices"]):
        a = dist[:, v]
        check(entry["vertex"] == v + 1, "vertex numbering")
        check(close(entry["rms_mm"], math.sqrt(np.mean(a ** 2))), "vertex %d RMS" % (v + 1))
        check(close(entry["max_mm"], a.max()), "vertex %d max" % (v + 1))
        check(close(entry["p95_mm"], np.percentile(a, 95)), "vertex %d p95" % (v + 1))
        if model["cov"] is not None:
            s = np.hypot(x[:, v, 7], x[:, v, 8])
            check(close(entry["mean_standard_error_mm"], s.mean(), rel=1e-7), "vertex %d mean SE" % (v + 1))
            check(close(entry["max_standard_error_mm"], s.max(), rel=1e-7), "vertex %d max SE" % (v + 1))
    check(summary["model"]["model_id"] == model["id"], "model id")
    check(summary["data"]["pressures_mm"] == sorted(set(d.tolist())), "distinct pressures")
    check(summary["data"]["inclinations_deg"] == sorted(set(t.tolist())), "distinct inclinations")

    # --- the page -----------------------------------------------------------
    text = open(args.dir + "/index.html", encoding="utf-8").read()
    page = PageParser()
    page.feed(text)
    page.close()
    for tag, a in page.tags:
        check(tag not in ("script", "link", "iframe", "object", "embed", "img"), "element <%s> in the page" % tag)
        for k, value in a.items():
            if value and k in ("src", "href", "xlink:href", "style") and ("//" in value or "url(" in value):
                problems.append("external reference %s=%s" % (k, value))
    check("@import" not in text and "http://" not in text.replace("http://www.w3.org/2000/svg", ""),
          "a network address in the page")
    check("https://" not in text, "a network address in the page")
    for key, entry in [("total-rms", summary["errors"]["total_rms_mm"])]:
        check(key in page.ids and close(float(page.ids[key]["data-value"]), entry, rel=1e-8), key)
    for entry in summary["errors"]["coordinates"]:
        for fig in ("rms", "max", "p95"):
            key = fig + "-" + entry["name"]
            check(key in page.ids and close(float(page.ids[key]["data-value"]), entry[fig + "_mm"], rel=1e-8), key)
    for entry in summary["errors"]["vertices"]:
        key = "rms-vertex%d" % entry["vertex"]
        check(key in page.ids and close(float(page.ids[key]["data-value"]), entry["rms_mm"], rel=1e-8), key)

    # Each inline SVG is well-formed XML; count what the figures hold.
    svgs = []
    start = 0
    while True:
        i = text.find("<svg", start)
        if i < 0:
            break
        j = text.find("</svg>", i) + len("</svg>")
        svgs.append(ET.fromstring(text[i:j]))
        start = j
    check(len(svgs) >= 8 + 8 + 3, "only %d figures" % len(svgs))
    n_d, n_t = len(summary["data"]["pressures_mm"]), len(summary["data"]["inclinations_deg"])
    error_maps = [s for s in svgs if s.find(SVG + "title").text.endswith(": RMS error")]
    check(len(error_maps) == 8, "%d error heat maps" % len(error_maps))
    for s in error_maps:
        cells = [e for e in s.iter(SVG + "rect") if e.get("class") == "cell"]
        check(len(cells) == n_d * n_t, "heat map with %d cells, grid %d x %d" % (len(cells), n_d, n_t))
    # Cell values: RMS distance over the footprints at each (d, θ).
    vertex1 = error_maps[0]
    for e in vertex1.iter(SVG + "rect"):
        if e.get("class") != "cell":
            continue
        cd, ct = float(e.get("data-x")), float(e.get("data-y"))
        at = (np.abs(d - cd) < 1e-3) & (np.abs(t - ct) < 1e-3)
        if at.any():
            want = math.sqrt(np.mean(dist[at, 0] ** 2))
            check(abs(float(e.get("data-value")) - want) <= 1e-5 * max(1.0, want),
                  "vertex 1 cell (%g, %g): %s, want %g" % (cd, ct, e.get("data-value"), want))
        else:
            check(e.get("data-value") == "nan", "a cell without data has a value")
    cv = summary["cross_validation"]["orders"]
    if cv:
        points = [e for s in svgs for e in s.iter(SVG + "circle") if e.get("class") == "point"
                  and s.find(SVG + "title").text.startswith("cross-validation")]
        finite = [o for o in cv if o["rms_mm"] is not None and math.isfinite(o["rms_mm"])]
        check(len(points) == len(finite), "CV curve has %d points for %d orders" % (len(points), len(finite)))
    if model["outliers"]:
        check("outlier-table" in page.ids, "no outlier table")
    if problems:
        for p in problems:
            print("check_fit_report: " + p)
        return 1
    print("check_fit_report: ok (%d footprints, %d figures)" % (summary["data"]["footprints"], len(svgs)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
