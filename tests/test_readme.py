"""The README's examples run, and it stays a short page whose links lead somewhere."""

from __future__ import annotations

import doctest
import re
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def test_readme_examples_run(tmp_path, monkeypatch):
    """Every ``>>>`` example of the README, outputs compared (the comparison example
    writes its results and agents under the working directory: a temporary one)."""
    monkeypatch.chdir(tmp_path)
    result = doctest.testfile(str(README), module_relative=False,
                              optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.attempted >= 15
    assert result.failed == 0
    assert (tmp_path / "results" / "readme" / "summary.csv").is_file()


def test_readme_is_short_and_its_links_exist():
    text = README.read_text(encoding="utf-8")
    assert len(text.split()) < 1200
    links = re.findall(r"\]\(([^)#]+)(?:#[^)]*)?\)", text)
    assert links
    for link in links:
        assert (README.parent / link).exists(), link


def test_every_relative_link_of_the_docs_exists():
    """README and docs/*.md: each link to a file of the repository (images included)
    names one that exists."""
    pages = [README, *sorted((README.parent / "docs").glob("*.md"))]
    missing = []
    for page in pages:
        for link in re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", page.read_text(encoding="utf-8")):
            if "://" in link or link.startswith("mailto:"):
                continue
            if not (page.parent / link).exists():
                missing.append(f"{page.name}: {link}")
    assert not missing
