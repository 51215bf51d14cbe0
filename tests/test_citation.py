"""The paper is cited by its DOI, and nothing in the repository points outside it."""

import subprocess
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
DOI = "10.1155/2017/4275201"


def test_citation_cff_lists_the_paper_as_reference():
    doc = yaml.safe_load((ROOT / "CITATION.cff").read_text())
    assert doc["cff-version"] == "1.2.0" and doc["type"] == "software" and doc["title"]
    (paper,) = doc["references"]
    assert paper["doi"] == DOI and paper["journal"] == "Mathematical Problems in Engineering"
    assert [a["family-names"] for a in paper["authors"]] == ["Liang", "Wan", "Zhang"]


def test_readme_cites_the_doi_and_no_tracked_file_refers_to_a_path_outside_the_repository():
    assert f"doi:{DOI}" in (ROOT / "README.md").read_text()
    files = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True).stdout.split()
    outside_path = "../" + "shared"  # spelt in two parts, so that this file is no match itself
    outside = [f for f in files if (ROOT / f).is_file() and outside_path in (ROOT / f).read_text(errors="replace")]
    assert outside == []
