"""The report's files: written atomically, CSV and GeoJSON that parse back, markdown and HTML
that hold the computed figures, example frames embedded and checked."""
import base64
import csv
import json
import os
import re

import pytest

import report_fixtures as fx
from orchard_bringup.report import atomic, write_report
from orchard_bringup.report import html_page as html_page_module
from orchard_bringup.report import writer

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture
def folder(tmp_path):
    return fx.write_inputs(tmp_path)


def read(folder, name):
    with open(os.path.join(folder, name), encoding="utf-8") as f:
        return f.read()


def test_every_file_written(folder):
    report = write_report(folder)
    for name in report["files"]:
        assert os.path.getsize(os.path.join(folder, name)) > 0, name
    for name in ("report_top_view.png", "report_height.png", "report_height_errors.png"):
        with open(os.path.join(folder, name), "rb") as f:
            assert f.read(8) == PNG_MAGIC
    assert not [n for n in os.listdir(folder) if n.startswith(".tmp-")]


def test_error_while_rendering_keeps_older_report_intact(folder, monkeypatch):
    write_report(folder)
    before = {n: read(folder, n) for n in ("report.json", "report.md", "report.html", "report_trees.csv")}

    def boom(*args, **kwargs):
        raise RuntimeError("disk on fire")
    monkeypatch.setattr(html_page_module, "render", boom)
    p = fx.perception()
    p["machine"] = "Another CPU"
    fx.write_json(os.path.join(folder, "perception.json"), p)
    with pytest.raises(RuntimeError, match="disk on fire"):
        write_report(folder)
    assert {n: read(folder, n) for n in before} == before
    assert not [n for n in os.listdir(folder) if n.startswith(".tmp-")]


def test_error_while_writing_report_json_leaves_no_half_file(folder, monkeypatch):
    write_report(folder)
    old = read(folder, "report.json")
    real_replace = os.replace

    def failing_replace(src, dst):
        if dst.endswith("report.json"):
            raise OSError("no space left on device")
        return real_replace(src, dst)
    monkeypatch.setattr(atomic.os, "replace", failing_replace)
    with pytest.raises(OSError, match="no space left"):
        write_report(folder)
    assert read(folder, "report.json") == old
    json.loads(old)
    assert not [n for n in os.listdir(folder) if n.startswith(".tmp-")]


def test_atomic_write_failure_mid_write_keeps_old_file(tmp_path):
    path = str(tmp_path / "f.txt")
    atomic.atomic_write_text(path, "old\n")
    with pytest.raises(TypeError):
        atomic.atomic_write_bytes(path, "not bytes")  # fails inside f.write
    assert open(path).read() == "old\n"
    assert os.listdir(str(tmp_path)) == ["f.txt"]


def test_report_json_written_last(folder, monkeypatch):
    order = []
    real = atomic.atomic_write_bytes
    monkeypatch.setattr(atomic, "atomic_write_bytes", lambda path, data: (order.append(os.path.basename(path)),
                                                                          real(path, data)))
    write_report(folder)
    assert order[-1] == "report.json" and "report.html" in order


def test_csv_parses_back(folder):
    report = write_report(folder)
    with open(os.path.join(folder, "report_trees.csv"), newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == len(report["trees"]) == 4
    first = rows[0]
    assert first["id"] == "10" and first["truth_id"] == "0" and first["estimated"] == "true"
    assert float(first["height_pcp"]) == pytest.approx(2.10)
    assert first["height_pcp_n"] == "3"
    assert float(first["height_pcp_error_cm"]) == pytest.approx(10.0)
    assert float(first["trunk_diameter_pcp"]) == pytest.approx(0.11)
    assert first["trunk_diameter_pcp_stem_views"] == "1"          # of its views, one saw the stem alone
    assert float(first["crown_width_pcp"]) == pytest.approx(1.1)
    assert first["height_yolov3"] == ""  # did not run: empty, not 0
    assert rows[2]["height_yolov3-tiny"] == "" and rows[2]["height_yolov3-tiny_n"] == ""
    missed = rows[3]
    assert missed["estimated"] == "false" and missed["truth_id"] == "3" and float(missed["truth_x"]) == 1.5


def test_geojson_parses_back(folder):
    write_report(folder)
    gj = json.loads(read(folder, "trees.geojson"))
    assert gj["type"] == "FeatureCollection" and "crs" not in gj
    assert gj["coordinate_frame"]["frame"] == "map" and gj["coordinate_frame"]["units"] == "m"
    feats = gj["features"]
    assert [f["properties"]["kind"] for f in feats] == ["estimated"] * 3 + ["missed_true_tree"]
    first = feats[0]
    assert first["geometry"] == {"type": "Point", "coordinates": [pytest.approx(0.02), pytest.approx(-0.01)]}
    assert first["properties"]["height"]["fused"]["mean"] == 2.05
    assert first["properties"]["truth"]["height"] == 2.0
    assert feats[3]["geometry"]["coordinates"] == [1.5, 4.0]


def _md_row(md, first_cell):
    for line in md.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if cells and cells[0] == first_cell:
            return cells
    raise AssertionError("no row %r in report.md" % first_cell)


def test_markdown_tables_hold_computed_figures(folder):
    write_report(folder)
    md = read(folder, "report.md")
    assert "Table 1" in md and "Table 2" in md
    tiny50 = _md_row(md, "YOLOv3-tiny IoU 0.50")
    assert tiny50[1:6] == ["80.00 %", "52.86 %", "80.00 %", "63.99 %", "75.00 %"]
    assert tiny50[6:8] == ["24", "23"] and tiny50[10:12] == ["12.50", "104.2"]
    pcp = _md_row(md, "Point Cloud Processing")
    assert pcp[1:5] == ["90.91 %", "76.72 %", "96.15 %", "86.20 %"]
    heights = [line for line in md.splitlines() if line.startswith("| Point Cloud Processing |")]
    table2_pcp = [c.strip() for c in heights[1].strip("|").split("|")]
    assert table2_pcp[1:7] == ["8.33", "20.4", "2.89", "18.02", "3 / 4", "25 / 25"]
    assert _md_row(md, "YOLOv3")[1] == "not run"
    assert "YOLOv3 did not run: no trained YOLOv3 weights" in md
    assert _md_row(md, "max deviation (m)")[1:3] == ["0.042", "0.05"]
    assert _md_row(md, "scouting path (m)")[1] == "123.4"
    assert _md_row(md, "collection path (m)")[1] == "56.7"
    for name in ("report_top_view.png", "report_height.png", "report_height_errors.png",
                 "frames/example_0.png"):
        assert "](%s)" % name in md


def test_html_is_self_contained(folder):
    report = write_report(folder)
    page = read(folder, "report.html")
    sources = re.findall(r'<img src="([^"]+)"', page)
    assert len(sources) == len(report["plots"]) + 1  # the figures and the example frame
    for src in sources:
        assert src.startswith("data:image/png;base64,")
        assert base64.b64decode(src.split(",", 1)[1]).startswith(PNG_MAGIC)
    assert base64.b64decode(sources[-1].split(",", 1)[1]) == fx.PNG_1X1
    assert "<td>80.00 %</td>" in page and "8.33" in page
    assert not re.search(r'<(img|script|link)[^>]+(src|href)="(?!data:)[^"]*\.(png|js|css)"', page)


def test_example_outside_folder_or_not_png_is_not_embedded(folder):
    p = fx.perception()
    with open(os.path.join(folder, "frames", "text.png"), "w") as f:
        f.write("not an image")
    p["examples"] += [{"file": "../escape.png", "stamp": 1.0, "methods": []},
                      {"file": "frames/text.png", "stamp": 2.0, "methods": []}]
    fx.write_json(os.path.join(folder, "perception.json"), p)
    report = write_report(folder)
    ex = report["examples"]
    assert [e["exists"] for e in ex] == [True, False, False]
    assert "outside the output folder" in ex[1]["problem"] and "not a PNG" in ex[2]["problem"]
    assert len(re.findall(r"<img ", read(folder, "report.html"))) == len(report["plots"]) + 1


def test_stale_figure_removed_when_its_data_is_gone(folder):
    write_report(folder)
    assert os.path.exists(os.path.join(folder, "report_height.png"))
    os.unlink(os.path.join(folder, "perception.json"))
    report = write_report(folder)
    assert "report_height.png" not in report["plots"]
    assert not os.path.exists(os.path.join(folder, "report_height.png"))
    assert os.path.exists(os.path.join(folder, "report_top_view.png"))  # truth and paths still there


def test_render_touches_no_file(folder):
    before = sorted(os.listdir(folder))
    writer.render(folder, writer.load_inputs(folder))
    assert sorted(os.listdir(folder)) == before
