"""The documentation site builds without a warning, and the README's links land.

`mkdocs build --strict` (the pinned mkdocs and Material theme of requirements-docs.txt)
fails on any warning: a link to a page or an anchor that does not exist, or a page that
is not in the navigation (mkdocs.yml's `validation` section). The README is not part of
the site, so its relative links are checked here against the files and the built pages.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path
from urllib.parse import urlsplit

import pytest

ROOT = Path(__file__).resolve().parents[2]


def build_site(out: Path) -> subprocess.CompletedProcess[str]:
    # Not --quiet: mkdocs then drops the warnings before --strict counts them.
    env = dict(os.environ, NO_MKDOCS_2_WARNING="1")
    return subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict",
         "--config-file", str(ROOT / "mkdocs.yml"), "--site-dir", str(out)],
        cwd=ROOT, env=env, capture_output=True, text=True, check=False,
    )


def page_html(site: Path, doc: str) -> Path:
    """The built page of docs/<doc> (mkdocs' default directory URLs)."""
    stem = doc[: -len(".md")]
    return site / "index.html" if stem == "index" else site / stem / "index.html"


def github_slug(heading: str) -> str:
    """The anchor GitHub gives a README heading."""
    text = re.sub(r"[^\w\- ]", "", heading.strip().lower())
    return text.replace(" ", "-")


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("docs") / "site"
    result = build_site(out)
    assert result.returncode == 0, (
        "mkdocs build --strict failed (is requirements-docs.txt installed?):\n"
        + result.stdout + result.stderr)
    return out


def test_mkdocs_builds_strict(site):
    assert (site / "index.html").is_file()
    assert (site / "environments" / "index.html").is_file()


def test_readme_links_resolve(site):
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    targets = re.findall(r"\]\(([^)\s]+)\)", readme)
    assert targets, "the README links to nothing"
    headings = {github_slug(h) for h in re.findall(r"^#+ (.+)$", readme, flags=re.M)}
    broken = []
    for target in targets:
        parts = urlsplit(target)
        if parts.scheme:
            continue
        if target.startswith("#"):
            if target[1:] not in headings:
                broken.append(f"{target}: no such heading in README.md")
            continue
        path = ROOT / parts.path
        if not path.exists():
            broken.append(f"{target}: no file {parts.path}")
            continue
        if parts.fragment:
            rel = path.relative_to(ROOT)
            if rel.parts[0] != "docs" or path.suffix != ".md":
                broken.append(f"{target}: an anchor outside the docs pages")
                continue
            html = page_html(site, str(Path(*rel.parts[1:]))).read_text(encoding="utf-8")
            if f'id="{parts.fragment}"' not in html:
                broken.append(f"{target}: no anchor #{parts.fragment}")
    assert not broken, "broken links in README.md:\n" + "\n".join(broken)
