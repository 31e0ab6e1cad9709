#!/usr/bin/env python3
"""Checks a plot's SVG with a real XML parser against what the layout produced.

usage: check_svg.py PLOT.svg EXPECTED.json

EXPECTED.json (written by the render test from the layout): counts of curves, markers, text
elements and dashed legend swatches, the font family, and which axes are logarithmic. Exits 1
with a message on the first mismatch."""
import json
import re
import sys
import xml.etree.ElementTree as ET

NS = "{http://www.w3.org/2000/svg}"


def fail(msg):
    print(f"{sys.argv[1]}: {msg}")
    sys.exit(1)


def main():
    root = ET.parse(sys.argv[1]).getroot()  # raises (exit 1) on malformed XML
    want = json.load(open(sys.argv[2], encoding="utf-8"))
    if root.tag != NS + "svg":
        fail(f"root element is {root.tag}, not svg")
    if want["font_family"] not in root.get("font-family", ""):
        fail(f"font-family {root.get('font-family')!r} does not name {want['font_family']!r}")

    def of_class(tag, cls):
        return [e for e in root.iter(NS + tag) if e.get("class") == cls]

    counts = {
        "curve": len(of_class("polyline", "curve")),
        "marker": len(of_class("circle", "marker")),
        "text": len(list(root.iter(NS + "text"))),
        "dashed_swatch": len([e for e in of_class("polyline", "swatch") if e.get("stroke-dasharray")]),
        "error_bar": len(of_class("polyline", "error-bar")),
    }
    for key, n in counts.items():
        if n != want[key]:
            fail(f"{n} {key} elements, the layout made {want[key]}")

    for text in root.iter(NS + "text"):
        whole = "".join(text.itertext())
        if "_" in whole or "^" in whole:
            fail(f"label {whole!r} prints its markup")
        # Without it a viewer drops the space at the start of the run after a subscript.
        if text.get("{http://www.w3.org/XML/1998/namespace}space") != "preserve":
            fail(f"label {whole!r} does not keep its spaces (xml:space)")

    for axis in ("x", "y"):
        if want[f"log_{axis}"] is None:
            continue
        labels = of_class("text", f"tick-label-{axis}")
        if not labels:
            fail(f"no tick labels on the {axis} axis")
        for t in labels:
            spans = list(t)
            if want[f"log_{axis}"]:
                # 10 then a raised exponent: <tspan>10</tspan><tspan class="sup" dy="-..">k</tspan>
                ok = (len(spans) == 2 and spans[0].text == "10" and spans[1].get("class") == "sup"
                      and re.fullmatch(r"−?\d+", spans[1].text or "") is not None
                      and float(spans[1].get("dy", "0")) < 0)
                if not ok:
                    fail(f"log-axis tick label {''.join(t.itertext())!r} is not 10^k with a raised k")
            elif spans or re.fullmatch(r"−?-?\d+(\.\d+)?", t.text or "") is None:
                fail(f"linear-axis tick label {''.join(t.itertext())!r} is not a plain number")
    print(f"{sys.argv[1]}: ok {counts}")


main()
