"""make_report's command line: rebuild every report file of an output folder from its JSON files."""
import argparse
import sys

from .browser_check import BrowserCheckError, broken_images, check_html
from .inputs import INPUT_FILES, ReportInputError
from .writer import write_report

EXIT_OK, EXIT_ERROR, EXIT_BROKEN_PAGE = 0, 1, 3


def parser():
    p = argparse.ArgumentParser(
        prog="make_report",
        description="Rebuild report.json, report.md, report.html, report_trees.csv, trees.geojson and the "
                    "report_*.png figures in OUTPUT_DIR from %s (each optional; a bag played back has no "
                    "mission and no truth). Keys are documented in orchard_bringup/REPORT.md."
                    % ", ".join(INPUT_FILES),
        epilog="Exit status: 0 written; 1 the folder is missing or an input is unreadable (nothing is "
               "changed); 2 bad arguments; 3 --check-html found an image that does not render.")
    p.add_argument("output_dir", metavar="OUTPUT_DIR", help="the mission's or playback's output folder")
    p.add_argument("--check-html", action="store_true",
                   help="then open report.html in a headless Chromium and check that every image decodes")
    p.add_argument("-q", "--quiet", action="store_true", help="print nothing on success")
    return p


def main(argv=None):
    args = parser().parse_args(argv)
    try:
        report = write_report(args.output_dir)
    except (FileNotFoundError, ReportInputError) as e:
        print("make_report: error: %s" % e, file=sys.stderr)
        return EXIT_ERROR
    if not args.quiet:
        inputs = ", ".join(k for k, present in report["inputs"].items() if present) or "no input file"
        print("make_report: wrote %s in %s (from %s)" % (", ".join(report["files"]), args.output_dir, inputs))
    if args.check_html:
        import os
        try:
            result = check_html(os.path.join(args.output_dir, "report.html"))
        except BrowserCheckError as e:
            print("make_report: error: %s" % e, file=sys.stderr)
            return EXIT_ERROR
        broken = broken_images(result)
        if broken:
            print("make_report: report.html: %d of %d images do not render: %s" % (
                len(broken), len(result["images"]), ", ".join(i["alt"] or "?" for i in broken)), file=sys.stderr)
            return EXIT_BROKEN_PAGE
        if not args.quiet:
            print("make_report: report.html renders in %s with all %d images" % (result["browser"],
                                                                                 len(result["images"])))
    return EXIT_OK
