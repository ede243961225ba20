"""The standard leaderboard page reads in a browser: at 1280 px no table is wider than the page's column.

Builds the documentation site with mkdocs and measures every rendered table in headless Chromium
(Debian's ``chromium`` package). Skipped where no Chromium is installed.
"""

import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
BROWSER = shutil.which("chromium") or shutil.which("chromium-browser")
FLAGS = (
    "--headless --no-sandbox --disable-gpu --disable-quic --no-first-run --disable-background-networking "
    "--disable-component-update --disable-sync"
).split()
MEASURE = """<script>window.addEventListener('load', function () {
  var wide = [], tables = document.querySelectorAll('table');
  tables.forEach(function (t, i) {
    if (t.scrollWidth > t.parentElement.clientWidth) {
      wide.push(t.rows[0].textContent.replace(/\\s+/g, '|') + ' ' + t.scrollWidth + '>' + t.parentElement.clientWidth);
    }
  });
  var pre = document.createElement('pre');
  pre.id = 'measured';
  pre.textContent = tables.length + ' tables; page ' + document.documentElement.scrollWidth + '; wide: ' + wide.join(' ; ');
  document.body.appendChild(pre);
});</script>"""


@pytest.mark.skipif(BROWSER is None, reason="no chromium installed (Debian: apt-get install chromium)")
def test_no_table_of_the_standard_leaderboard_scrolls_sideways_at_1280_px(tmp_path):
    site = tmp_path / "site"
    subprocess.run([sys.executable, "-m", "mkdocs", "build", "-q", "-d", str(site)], cwd=ROOT, check=True, timeout=300)
    page = site / "results" / "standard" / "index.html"
    measured = page.with_name("measured.html")
    measured.write_text(page.read_text(encoding="utf-8").replace("</body>", MEASURE + "</body>"), encoding="utf-8")
    dom = subprocess.run(
        [
            BROWSER,
            *FLAGS,
            f"--user-data-dir={tmp_path / 'profile'}",
            "--window-size=1280,900",
            "--dump-dom",
            measured.as_uri(),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    ).stdout
    found = re.search(r'<pre id="measured">(\d+) tables; page (\d+); wide: ([^<]*)</pre>', dom)
    assert found, "Chromium rendered no measurement"
    tables, page_width, wide = int(found[1]), int(found[2]), found[3]
    assert tables >= 10  # the leaderboard's tables were included
    assert wide == "" and page_width <= 1280, wide
