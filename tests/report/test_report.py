"""The report: files, content, self-containment, and every figure rendering in headless Chromium."""
import json
import re
import shutil
import subprocess

import pytest
from click.testing import CliRunner

from rrl_bench.cli import main
from rrl_bench.report import write_report

from .synth import make_suite

CHROMIUM = next((shutil.which(n) for n in ("chromium", "chromium-browser", "google-chrome") if shutil.which(n)), None)
CHROME_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                "--disable-background-networking", "--disable-component-update", "--disable-sync",
                "--virtual-time-budget=10000"]
# Appended to a copy of the page: records, per <img>, whether the browser decoded it.
PROBE = ("<script>window.addEventListener('load',()=>{for(const i of document.images){"
         "i.setAttribute('data-natural-width',i.naturalWidth);i.setAttribute('data-complete',i.complete)}"
         "document.body.setAttribute('data-probed','1')});</script>")
FIGURES = {"headline", "learning-curves", "condition-scores", "robustness", "iqm", "compute-cost"}


@pytest.fixture(scope="module")
def official(tmp_path_factory):
    root = tmp_path_factory.mktemp("store")
    make_suite(root, tasks=("adroit/door", "dmc/cartpole-swingup"), methods=("RRL", "FERM", "DAPG(State)"))
    return write_report(root / "synth-quick", gallery=False, reps=300)


@pytest.fixture(scope="module")
def with_gallery(tmp_path_factory):
    root = tmp_path_factory.mktemp("store")
    make_suite(root, tasks=("dmc/cartpole-swingup",), methods=("DAPG(State)",), seeds=(0,),
               conditions=("clean", "object-color", "sensor-noise"))
    return write_report(root / "synth-quick", reps=200)


def test_gallery_shows_clean_and_the_visual_conditions(with_gallery):
    html = with_gallery.read_text()
    assert 'data-figure="gallery-dmc_cartpole-swingup"' in html
    assert "dmc/cartpole-swingup: clean, object-color</h3>" in html  # sensor noise is invisible: not shown
    assert (with_gallery.parent / "gallery" / "dmc_cartpole-swingup.png").stat().st_size > 1000


def test_writes_html_markdown_and_summary(official):
    out = official.parent
    assert {p.name for p in out.iterdir()} >= {"index.html", "report.md", "results.json", "figures"}
    summary = json.loads((out / "results.json").read_text())
    assert summary["kind"] == "rrl-bench-summary" and summary["official"] is True
    assert {s["task"] for s in summary["scores"]} == {"adroit/door", "dmc/cartpole-swingup"}
    md = (out / "report.md").read_text()
    assert "## Scores" in md and "## Compute cost (mean per run)" in md and "UNOFFICIAL" not in md
    assert "| adroit/door | RRL | success % | 3 |" in md


def test_html_is_self_contained_with_every_figure(official):
    html = official.read_text()
    assert not re.search(r"""(src|href)=["']?(https?:|//|file:)""", html)
    ids = set(re.findall(r'data-figure="([^"]+)"', html))
    assert ids == FIGURES
    assert html.count('src="data:image/png;base64,') == len(FIGURES)
    assert "UNOFFICIAL" not in html and "Provenance" in html and "abc1234" in html


def test_unofficial_runs_are_labelled(tmp_path):
    make_suite(tmp_path, profile="smoke", weights="random", tasks=("adroit/door",), methods=("RRL",), seeds=(0,))
    html = write_report(tmp_path / "synth-smoke", gallery=False, reps=200).read_text()
    assert 'id="unofficial"' in html and "profile &#x27;smoke&#x27;" in html and "random encoder weights" in html


def test_report_command_on_a_store_and_on_bad_input(tmp_path):
    make_suite(tmp_path, suite="a", tasks=("adroit/door",), methods=("RRL",), seeds=(0,))
    make_suite(tmp_path, suite="b", tasks=("adroit/door",), methods=("RRL",), seeds=(0,))
    res = CliRunner().invoke(main, ["report", str(tmp_path), "--no-gallery", "--reps", "200"])
    assert res.exit_code == 0, res.output
    assert len(res.output.split()) == 2 and all((tmp_path / f"{s}-quick" / "report" / "index.html").exists() for s in "ab")
    (tmp_path / "empty").mkdir()
    res = CliRunner().invoke(main, ["report", str(tmp_path / "empty")])
    assert res.exit_code == 2 and "results.json" in res.output


def _probe(html_path, tmp_path):
    page = tmp_path / "probe.html"
    page.write_text(html_path.read_text() + PROBE)
    out = subprocess.run([CHROMIUM, *CHROME_FLAGS, f"--user-data-dir={tmp_path / 'profile'}", "--dump-dom",
                          page.as_uri()], capture_output=True, text=True, timeout=90)
    assert 'data-probed="1"' in out.stdout, out.stderr[-2000:]
    return re.findall(r"<img[^>]*>", out.stdout)


@pytest.mark.skipif(CHROMIUM is None, reason="chromium not installed (CI: apt-get install -y chromium)")
def test_every_figure_renders_in_chromium(official, with_gallery, tmp_path):
    imgs = _probe(official, tmp_path)
    assert len(imgs) == len(FIGURES)
    gallery_imgs = _probe(with_gallery, tmp_path)
    assert len(gallery_imgs) == with_gallery.read_text().count("<figure ") >= 3  # scores, cost, gallery at least
    for tag in imgs + gallery_imgs:
        width = int(re.search(r'data-natural-width="(\d+)"', tag).group(1))
        assert width > 100 and 'data-complete="true"' in tag, tag[:200]


@pytest.mark.skipif(CHROMIUM is None, reason="chromium not installed (CI: apt-get install -y chromium)")
def test_chromium_probe_catches_a_broken_figure(official, tmp_path):
    broken = tmp_path / "broken.html"
    html = official.read_text()
    broken.write_text(html.replace("base64,iVBOR", "base64,AAAA", 1))  # corrupt the first PNG
    widths = [int(re.search(r'data-natural-width="(\d+)"', t).group(1)) for t in _probe(broken, tmp_path)]
    assert widths.count(0) == 1
