"""report.html in a real browser (issue 15): one report of each kind (run, compare, sweep,
characterize, ts validate, ts synthesize) is loaded in headless Chromium (Debian's
`chromium`) at 1280 px and 800 px wide. In the DOM, no table may be wider than its
container unless it sits in a horizontally scrolling wrapper, the page itself may not
scroll sideways, and every plot (inline SVG) and image must have rendered with a size.
Screenshots are saved beside the test output (pytest's tmp directory, path printed).

The check runs in a copy of each report with a script appended (the reports themselves
have no scripts); Chromium's --dump-dom returns the page after the script ran.
ridelab is the binary in $RIDELAB (default target/debug/ridelab).
"""

import json
import os
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
RIDELAB = os.environ.get("RIDELAB", str(ROOT / "target" / "debug" / "ridelab"))
CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"

REPORTS = {
    "run": ["run", "studies/model-comparison/quarter-bump-hole.toml"],
    "compare": ["compare", "studies/model-comparison/compare-bump-hole.toml"],
    "sweep": ["sweep", "studies/sensitivity/body-mass.toml"],
    "characterize": ["characterize", "studies/mr-damper/study001.toml"],
    "ts-validate": ["ts", "validate", "studies/ts-affine-example/model.toml"],
    "ts-synthesize": ["ts", "synthesize", "studies/ts-affine-example/model.toml"],
}

CHECK = """
<script>
window.addEventListener('load', () => {
  const scrolls = (el) => {
    for (let p = el.parentElement; p && p !== document.documentElement; p = p.parentElement) {
      const ox = getComputedStyle(p).overflowX;
      if (ox === 'auto' || ox === 'scroll') return true;
    }
    return false;
  };
  const tables = [...document.querySelectorAll('table')].map((t, i) => {
    const r = t.getBoundingClientRect(), c = t.parentElement.getBoundingClientRect();
    return {i, width: r.width, container: c.width, scrolls: scrolls(t)};
  });
  const plots = [...document.querySelectorAll('svg, img')].map((e, i) => {
    const r = e.getBoundingClientRect();
    const loaded = e.tagName.toLowerCase() === 'img' ? (e.complete && e.naturalWidth > 0) : true;
    return {i, tag: e.tagName, width: r.width, height: r.height, loaded};
  });
  const out = document.createElement('pre');
  out.id = 'layout-check';
  out.textContent = JSON.stringify({
    viewport: window.innerWidth,
    page: document.documentElement.scrollWidth,
    tables, plots,
  });
  document.body.appendChild(out);
});
</script>
"""

FLAGS = [
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
    "--hide-scrollbars", "--virtual-time-budget=5000",
]


@pytest.fixture(scope="module")
def reports(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("reports")
    out = {}
    for kind, args in REPORTS.items():
        d = tmp / kind
        subprocess.run([RIDELAB, *args, "--out", str(d)], cwd=ROOT, check=True,
                       capture_output=True)
        out[kind] = d / "report.html"
        assert out[kind].is_file(), kind
    return tmp, out


def chromium(args, profile):
    return subprocess.run(
        [CHROMIUM, *FLAGS, f"--user-data-dir={profile}", *args],
        capture_output=True, text=True, timeout=120, check=True,
    )


def layout(page, width, profile):
    """The check's findings for `page` (a path) at `width` px."""
    dom = chromium([f"--window-size={width},1000", "--dump-dom", page.as_uri()], profile).stdout
    start = dom.index('<pre id="layout-check">') + len('<pre id="layout-check">')
    raw = dom[start:dom.index("</pre>", start)]
    raw = raw.replace("&quot;", '"').replace("&lt;", "<").replace("&gt;", ">").replace("&amp;", "&")
    return json.loads(raw)


def test_the_check_sees_a_table_running_off_the_page(tmp_path):
    """The check can fail: a wide table outside any scrolling wrapper is found."""
    cells = "".join(f"<td>column-{k}-with-a-long-name</td>" for k in range(30))
    page = tmp_path / "wide.html"
    page.write_text(f"<!DOCTYPE html><html><body><main><table><tr>{cells}</tr></table>"
                    f"</main>{CHECK}</body></html>")
    check = layout(page, 800, tmp_path / "profile")
    t = check["tables"][0]
    assert not t["scrolls"] and t["width"] > t["container"]
    assert check["page"] > 800


@pytest.mark.parametrize("width", [1280, 800])
@pytest.mark.parametrize("kind", list(REPORTS))
def test_report_fits_its_page_in_chromium(reports, kind, width, tmp_path):
    if not Path(CHROMIUM).exists():
        pytest.fail(f"Chromium not found at {CHROMIUM}: install Debian's `chromium`")
    tmp, paths = reports
    page = tmp / f"{kind}-{width}-checked.html"
    html = paths[kind].read_text()
    assert "<script" not in html, "reports carry no scripts"
    page.write_text(html.replace("</body>", CHECK + "</body>"))
    check = layout(page, width, tmp_path / "profile")
    assert check["viewport"] == width
    assert check["page"] <= width, f"{kind} at {width} px: the page scrolls sideways ({check['page']} px)"
    assert check["tables"], f"{kind}: a report has tables"
    for t in check["tables"]:
        assert t["scrolls"] or t["width"] <= t["container"] + 0.5, f"{kind} at {width} px: table {t}"
    assert check["plots"], f"{kind}: no plots"
    for p in check["plots"]:
        assert p["loaded"] and p["width"] > 0 and p["height"] > 0, f"{kind} at {width} px: plot {p}"
    # A screenshot of the original report (no script), for a human look.
    shot = tmp / f"{kind}-{width}.png"
    chromium([f"--window-size={width},1600", f"--screenshot={shot}", paths[kind].as_uri()],
             tmp_path / "profile-shot")
    assert shot.is_file() and shot.stat().st_size > 10_000
    print(f"screenshot: {shot}")
