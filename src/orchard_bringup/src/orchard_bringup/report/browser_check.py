"""Open a report.html in a real headless browser and say whether every image decoded.

Debian 12's chromium-headless-shell (or chromium) loads a copy of the page with a small script
appended that, on the window's load event, writes each <img>'s state (complete, naturalWidth,
naturalHeight, whether its src is an embedded data: URI) into the DOM; --dump-dom prints that DOM
and we parse it back. --virtual-time-budget lets the page finish (images decoded, load handlers
run) before the dump, without a wall-clock wait."""
import json
import os
import re
import shutil
import subprocess
import tempfile

BROWSERS = ("chromium-headless-shell", "chromium", "chromium-browser", "google-chrome")
INSTALL_HINT = ("no headless browser found: install Debian's chromium-headless-shell "
                "(apt-get install chromium-headless-shell) or set ORCHARD_BROWSER to a Chromium binary")

PROBE = """
<script>
window.addEventListener("load", function () {
  var out = Array.from(document.images).map(function (i) {
    return {complete: i.complete, width: i.naturalWidth, height: i.naturalHeight,
            embedded: i.getAttribute("src").indexOf("data:image/") === 0, alt: i.alt};
  });
  var pre = document.createElement("pre");
  pre.id = "orchard-image-check";
  pre.textContent = JSON.stringify({title: document.title, images: out});
  document.body.appendChild(pre);
});
</script>
"""
RESULT = re.compile(r'<pre id="orchard-image-check">(.*?)</pre>', re.S)


class BrowserCheckError(RuntimeError):
    pass


def find_browser():
    chosen = os.environ.get("ORCHARD_BROWSER")
    if chosen:
        return chosen
    for name in BROWSERS:
        path = shutil.which(name)
        if path:
            return path
    raise BrowserCheckError(INSTALL_HINT)


def _unescape(text):
    return text.replace("&lt;", "<").replace("&gt;", ">").replace("&quot;", '"').replace("&#39;", "'") \
        .replace("&amp;", "&")


def check_html(path, timeout_s=120):
    """{"title", "images": [{complete, width, height, embedded, alt}], "browser"} for the page at path."""
    browser = find_browser()
    with open(path, encoding="utf-8") as f:
        page = f.read()
    # The probe goes in a copy in a folder of its own: an image that is a file beside the report
    # rather than embedded in it does not load there, as it would not once the page is mailed.
    with tempfile.TemporaryDirectory(prefix="orchard-browser-") as scratch:
        copy = os.path.join(scratch, "page.html")
        with open(copy, "w", encoding="utf-8") as f:
            f.write(page.replace("</body>", PROBE + "</body>") if "</body>" in page else page + PROBE)
        cmd = [browser, "--headless", "--disable-gpu", "--no-first-run",
               "--user-data-dir=" + os.path.join(scratch, "profile"),
               "--virtual-time-budget=10000", "--dump-dom", "file://" + copy]
        if hasattr(os, "geteuid") and os.geteuid() == 0:
            cmd.insert(1, "--no-sandbox")  # Chromium refuses to run as root with its sandbox
        try:
            proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout_s)
        except subprocess.TimeoutExpired:
            raise BrowserCheckError("%s did not finish loading %s within %d s" % (browser, path, timeout_s))
        except OSError as e:
            raise BrowserCheckError("cannot run the browser %s: %s. %s" % (browser, e.strerror or e, INSTALL_HINT))
    match = RESULT.search(proc.stdout)
    if proc.returncode != 0 or not match:
        raise BrowserCheckError("%s could not load %s (exit %d): %s" % (
            browser, path, proc.returncode, proc.stderr.strip().splitlines()[-1:] or "no output"))
    result = json.loads(_unescape(match.group(1)))
    result["browser"] = browser
    return result


def broken_images(result):
    """The images of a check_html result that did not decode (or are not embedded in the page)."""
    return [i for i in result["images"] if not (i["complete"] and i["width"] > 0 and i["height"] > 0
                                                 and i["embedded"])]
