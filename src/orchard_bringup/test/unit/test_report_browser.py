"""report.html opened in a real headless browser (Debian's chromium-headless-shell): the page
loads and every image in it decodes (naturalWidth > 0), none of them a file beside the page."""
import base64

import report_fixtures as fx
from orchard_bringup.report import write_report
from orchard_bringup.report.browser_check import broken_images, check_html
from orchard_bringup.report.cli import main


def test_report_renders_with_all_images(tmp_path):
    report = write_report(fx.write_inputs(tmp_path))
    result = check_html(str(tmp_path / "report.html"))
    assert result["title"] == "OrchardScout report"
    assert len(result["images"]) == len(report["plots"]) + 1 == 4  # three figures, one example frame
    assert broken_images(result) == []
    widths = sorted(i["width"] for i in result["images"])
    assert widths[0] == 1 and widths[-1] > 300  # the 1x1 example frame and real figures


def test_broken_image_is_caught(tmp_path):
    page = tmp_path / "page.html"
    good = "data:image/png;base64," + base64.b64encode(fx.PNG_1X1).decode()
    page.write_text('<html><head><title>t</title></head><body><img src="%s" alt="good">'
                    '<img src="data:image/png;base64,AAAA" alt="corrupt">'
                    '<img src="beside.png" alt="file"></body></html>' % good)
    (tmp_path / "beside.png").write_bytes(fx.PNG_1X1)
    result = check_html(str(page))
    assert [i["alt"] for i in broken_images(result)] == ["corrupt", "file"]


def test_make_report_check_html(tmp_path, capsys):
    folder = fx.write_inputs(tmp_path)
    assert main([folder, "--check-html"]) == 0
    assert "with all 4 images" in capsys.readouterr().out


def test_make_report_check_html_without_browser(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("ORCHARD_BROWSER", str(tmp_path / "no-such-browser"))
    assert main([fx.write_inputs(tmp_path), "--check-html", "-q"]) == 1
    err = capsys.readouterr().err
    assert "cannot run the browser" in err and "chromium-headless-shell" in err
