"""The quality report a user hands on: ``quality.png`` (field, photo footprints and centres, gaps)
and ``report.html``, one self-contained page with the map and the report's figures embedded as PNG
data, the headline figures and the per-lane overlap table. The page is built with ElementTree, so
every text is escaped."""

from __future__ import annotations

import base64
import xml.etree.ElementTree as ET
from pathlib import Path

from matplotlib.patches import Polygon as PolygonPatch

from gcs.report.photos import Photo
from gcs.report.plots import plt, save_map
from gcs.report.quality import FRONT_OVERLAP_MIN_PCT, SIDE_OVERLAP_MIN_PCT, Quality

STYLE = (
    "body{font-family:sans-serif;max-width:1100px;margin:1em auto;color:#222}"
    "table{border-collapse:collapse;margin:.5em 0}td,th{border:1px solid #bbb;padding:2px 8px}"
    "th{background:#eee}td.n{text-align:right}.low{color:#b00;font-weight:bold}"
    "img{max-width:100%;border:1px solid #ddd}figure{margin:.5em 0}"
)


def quality_map(q: Quality, photos: list[Photo], path: Path, title: str) -> Path:
    """Field, footprints, photo centres and gaps in east/north metres from home."""
    fig, ax = plt.subplots(figsize=(9, 7.5))
    if q.field_en is not None:
        ax.add_patch(
            PolygonPatch(
                list(q.field_en.exterior.coords), facecolor="#d9ead3", edgecolor="#38761d", label="field"
            )
        )
    first = True
    for p in photos:
        if p.footprint_en is not None:
            ax.add_patch(
                PolygonPatch(
                    p.footprint_en,
                    fill=False,
                    edgecolor="#3d85c6",
                    lw=0.4,
                    alpha=0.7,
                    label="footprint" if first else None,
                )
            )
            first = False
    for i, gap in enumerate(q.gaps_en):
        ax.add_patch(
            PolygonPatch(
                list(gap.exterior.coords),
                facecolor="#e06666",
                edgecolor="#990000",
                lw=0.6,
                label="gap (not imaged)" if i == 0 else None,
            )
        )
    if photos:
        ax.plot([p.east_m for p in photos], [p.north_m for p in photos], "o", ms=2, color="#073763")
        ax.plot([], [], "o", ms=2, color="#073763", label="photo centre")
    ax.autoscale_view()
    cov = q.summary.get("coverage_pct")
    subtitle = f"coverage {cov:.2f} %, {q.summary.get('gaps')} gap(s)" if cov is not None else "no field"
    return save_map(fig, ax, f"{title}\n{subtitle}", path)


def _spread_text(spread: dict | None, unit: str) -> str:
    if spread is None:
        return "-"
    return f"{spread['median']} {unit} (min {spread['min']}, max {spread['max']})"


def _rows(q: Quality, flight_summary: dict) -> list[tuple[str, str, bool]]:
    s = q.summary
    complete = {True: "yes", False: "no"}.get(flight_summary.get("mission_complete"), "-")
    return [
        ("photos", str(s["photos"]), False),
        ("field area", f"{s['field_area_m2']} m²" if "field_area_m2" in s else "-", False),
        (
            "coverage by the flown footprints",
            f"{s['coverage_pct']} %" if s.get("coverage_pct") is not None else "-",
            False,
        ),
        (
            "gaps",
            f"{s['gaps']} polygon(s), {s['gap_area_m2']} m²" if "gaps" in s else "-",
            bool(s.get("gaps")),
        ),
        ("height above ground", _spread_text(s["height_agl_m"], "m"), False),
        ("GSD achieved", _spread_text(s["gsd_cm"], "cm/px"), False),
        (
            f"front overlap (usual minimum {FRONT_OVERLAP_MIN_PCT:g} %)",
            _spread_text(s.get("front_overlap_pct"), "%"),
            bool(s.get("front_overlap_low")),
        ),
        (
            f"side overlap (usual minimum {SIDE_OVERLAP_MIN_PCT:g} %)",
            _spread_text(s.get("side_overlap_pct"), "%"),
            bool(s.get("side_overlap_low")),
        ),
        (f"photos tilted over {s['max_tilt_deg']:g}°", str(s["tilted_photos"]), bool(s["tilted_photos"])),
        ("mission complete", complete, complete == "no"),
        ("flight time", f"{flight_summary.get('flight_time_s')} s", False),
        ("cross-track error on lanes, RMS", f"{flight_summary.get('cte_lane_rms_m')} m", False),
    ]


def _table(parent: ET.Element, header: list[str], rows: list[list[str]], low: list[bool]) -> None:
    table = ET.SubElement(parent, "table")
    tr = ET.SubElement(table, "tr")
    for h in header:
        ET.SubElement(tr, "th").text = h
    for row, flag in zip(rows, low, strict=True):
        tr = ET.SubElement(table, "tr")
        for n, cell in enumerate(row):
            td = ET.SubElement(tr, "td", {"class": ("n" if n else "") + (" low" if flag and n else "")})
            td.text = cell


def _embed(parent: ET.Element, png: Path, caption: str) -> None:
    fig = ET.SubElement(parent, "figure")
    data = base64.b64encode(Path(png).read_bytes()).decode("ascii")
    ET.SubElement(fig, "img", {"src": f"data:image/png;base64,{data}", "alt": caption})
    ET.SubElement(fig, "figcaption").text = caption


def write_html(
    path: Path, title: str, q: Quality, flight_summary: dict, figures: dict[str, Path | str]
) -> Path:
    """The one-page report; ``figures``: caption -> PNG (the first is the map, shown on top)."""
    html = ET.Element("html", {"lang": "en"})
    head = ET.SubElement(html, "head")
    ET.SubElement(head, "meta", {"charset": "utf-8"})
    ET.SubElement(head, "title").text = title
    ET.SubElement(head, "style").text = STYLE
    body = ET.SubElement(html, "body")
    ET.SubElement(body, "h1").text = title
    rows = _rows(q, flight_summary)
    _table(body, ["figure", "value"], [[a, b] for a, b, _ in rows], [c for _, _, c in rows])
    items = list(figures.items())
    if items:
        _embed(body, Path(items[0][1]), items[0][0])
    lanes = q.summary.get("lanes") or []
    if lanes:
        ET.SubElement(body, "h2").text = "overlap per lane (min / median, %)"
        rows_l = [
            [
                str(lane["lane"]),
                lane["first_image"],
                str(lane["photos"]),
                *(
                    "-" if lane[k] is None else f"{lane[k]['min']} / {lane[k]['median']}"
                    for k in ("front_overlap_pct", "side_overlap_pct")
                ),
            ]
            for lane in lanes
        ]
        _table(body, ["lane", "first image", "photos", "front", "side"], rows_l, [False] * len(rows_l))
    for caption, png in items[1:]:
        _embed(body, Path(png), caption)
    ET.SubElement(body, "p").text = (
        "Files beside this page: photos.csv, geo.txt (OpenDroneMap), photos.geojson, photos.kml, "
        "gaps.geojson, quality.json."
    )
    path.write_text("<!DOCTYPE html>\n" + ET.tostring(html, encoding="unicode", method="html"))
    return path
