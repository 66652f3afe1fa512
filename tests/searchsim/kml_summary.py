"""Summaries of KML files as a JSON list (one per file argument), for tests/searchsim/test_outputs.cpp.

Each file is parsed by Python's own XML parser (a reader that is not searchsim's writer), and what
it holds is listed: the document's name, every Placemark LineString (name, its "uav" data value,
coordinates), every Point and every LinearRing. A file that is not well-formed XML fails here
with a non-zero exit.
"""
import json
import sys
import xml.etree.ElementTree as ET

NS = "{http://www.opengis.net/kml/2.2}"


def coordinates(element):
    text = element.find(NS + "coordinates").text or ""
    return [[float(v) for v in tuple_.split(",")] for tuple_ in text.split()]


def summary(path):
    root = ET.parse(path).getroot()
    document = root.find(NS + "Document")
    out = {"root": root.tag, "name": document.findtext(NS + "name"), "lines": [], "points": [], "polygons": []}
    for placemark in root.iter(NS + "Placemark"):
        data = {d.get("name"): d.findtext(NS + "value") for d in placemark.iter(NS + "Data")}
        for line in placemark.iter(NS + "LineString"):
            out["lines"].append({"name": placemark.findtext(NS + "name"), "uav": data.get("uav"),
                                 "coordinates": coordinates(line)})
        for point in placemark.iter(NS + "Point"):
            out["points"].append(coordinates(point))
        for ring in placemark.iter(NS + "LinearRing"):
            out["polygons"].append(coordinates(ring))
    return out


if __name__ == "__main__":
    json.dump([summary(path) for path in sys.argv[1:]], sys.stdout)
