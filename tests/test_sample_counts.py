"""Triangle counts within 1.10x of Triangle's on every sample (issue 15, item 4).

Each sample of tests/data (Triangle's own, read by PyPI triangle's reader) meshed by
delmesh's drop-in and by PyPI triangle with the same switches: -pq20 .. -pq33 and
-pq30a0.05 (point sets without the p: their convex hull). box.poly has no triangles at
these switches in Triangle (its hole takes all), and is left out.

diamond_02_00009 at -q20 had 26 triangles against Triangle's 20 (-q22: 28 against 23):
a circumcentre seeing a hull edge at 135 degrees was inserted (the bound's lens at -q20
lets pass what sees a subsegment below 140), the triangles between it and the edge were
skinny again, and four more points followed. Candidate Steiner points now give way to a
subsegment they see at 120 degrees or more (refine.CANDIDATE_LENS).
"""
from __future__ import annotations

import warnings
from pathlib import Path

import pytest
import triangle

import delmesh.compat.triangle as dropin

DATA = Path(__file__).parent / "data"
NAMES = ["A", "face", "double_hex", "square_circle_hole", "diamond_02_00009", "dots", "spiral", "ell"]
SWITCHES = ["pq20", "pq22", "pq25", "pq28", "pq30", "pq33", "pq30a0.05"]
BAR = 1.10


@pytest.mark.parametrize("switches", SWITCHES)
@pytest.mark.parametrize("name", NAMES)
def test_triangle_count_within_bar_of_triangle(name, switches):
    data = triangle.load(str(DATA), name)
    data = {k: v for k, v in data.items() if k in ("vertices", "segments", "holes", "vertex_markers",
                                                  "segment_markers")}
    if "segments" not in data:
        switches = switches.replace("p", "")  # a point set: its convex hull
    theirs = len(triangle.triangulate(data, switches + "Q")["triangles"])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ours = len(dropin.triangulate(data, switches)["triangles"])
    assert ours <= BAR * theirs, f"{name} -{switches}: {ours} triangles against Triangle's {theirs}"
