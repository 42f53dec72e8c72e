"""Reads DXF drawings written by `nbar render --dxf` with ezdxf, an independent DXF library, and
checks each: no errors in ezdxf's audit; the layers nbar writes; every link outline closed (each end
of a line or arc on LINKS meets exactly one other end); and, when given, the counts of pin holes,
ground pivots, slider blocks and traces.

usage: validate.py FILE.dxf[:holes=N,pivots=N,blocks=N,traces=N] ...
"""
import math
import sys

import ezdxf


def ends(e):
    if e.dxftype() == "LINE":
        return [e.dxf.start, e.dxf.end]
    return [e.start_point, e.end_point]


def check(path, expect):
    doc = ezdxf.readfile(path)
    audit = doc.audit()
    assert not audit.has_errors, f"{path}: ezdxf audit: {[str(x) for x in audit.errors]}"
    layers = {l.dxf.name for l in doc.layers}
    for name in ["LINKS", "HOLES", "GROUND", "TRACES", "LABELS"]:
        assert name in layers, f"{path}: no layer {name}"
    msp = doc.modelspace()
    outline = [e for e in msp if e.dxf.layer == "LINKS" and e.dxftype() in ("LINE", "ARC")]
    assert outline, f"{path}: no link outlines"
    size = max(abs(v) for e in outline for p in ends(e) for v in (p.x, p.y)) or 1.0
    points = [p for e in outline for p in ends(e)]
    for p in points:
        near = sum(1 for q in points if math.dist((p.x, p.y), (q.x, q.y)) <= 1e-9 * size)
        assert near == 2, f"{path}: an outline end at ({p.x}, {p.y}) meets {near - 1} others (1 expected)"
    counts = {
        "holes": sum(1 for e in msp if e.dxf.layer == "HOLES" and e.dxftype() == "CIRCLE"),
        "pivots": sum(1 for e in msp if e.dxf.layer == "GROUND" and e.dxftype() == "CIRCLE"),
        "blocks": sum(1 for e in msp if e.dxf.layer == "GROUND" and e.dxftype() == "POLYLINE" and e.is_closed),
        "traces": sum(1 for e in msp if e.dxf.layer == "TRACES" and e.dxftype() == "POLYLINE"),
    }
    for k, v in expect.items():
        assert counts[k] == v, f"{path}: {counts[k]} {k}, {v} expected"
    circles_closed = sum(1 for e in msp if e.dxf.layer == "LINKS" and e.dxftype() == "CIRCLE")
    print(f"{path}: {len(outline)} outline segments closed, {circles_closed} round links, {counts}")


for arg in sys.argv[1:]:
    path, _, spec = arg.partition(":")
    expect = {k: int(v) for k, v in (kv.split("=") for kv in spec.split(",") if kv)}
    check(path, expect)
print(len(sys.argv) - 1, "DXF files read back by ezdxf")
