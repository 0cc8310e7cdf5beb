"""The release's constants: the registry's root hash, the upload metadata, the citation."""

from __future__ import annotations

import json
import shutil

import yaml

from windswarm.config import PROJECT_ROOT
from windswarm.integrity import file_sha256
from windswarm.wind import release
from windswarm.wind.fetch import pack


def test_the_root_hash_is_the_committed_manifests():
    # fetch trusts a mirror's SHA256SUMS through this one constant
    assert release.RELEASE_SUMS_SHA256 == file_sha256(PROJECT_ROOT / "wind_data" / "SHA256SUMS")
    assert release.CANONICAL_URL is None  # not published: no URL is invented


def test_pack_writes_the_upload_metadata_that_the_citation_states(synthetic_dir, tmp_path):
    data = shutil.copytree(synthetic_dir, tmp_path / "wind")
    shutil.copy(PROJECT_ROOT / "wind_data" / "README.md", data / "README.md")
    pack(data, tmp_path / "dist", name="release")
    upload = json.loads((tmp_path / "dist" / ".zenodo.json").read_text())
    assert upload == release.upload_metadata()
    citation = yaml.safe_load((PROJECT_ROOT / "CITATION.cff").read_text())
    entry = next(r for r in citation["references"] if r["type"] == "data")
    assert entry["title"] == upload["title"]
    assert [a["name"] for a in entry["authors"]] == [c["name"] for c in upload["creators"]]
    assert entry["version"] == upload["version"] == release.DATASET_VERSION
    assert entry["date-released"] == upload["publication_date"] == release.DATE_CREATED
    assert entry["license"].lower() == upload["license"]
    assert entry["keywords"] == upload["keywords"]
    assert "doi" not in entry and "url" not in entry and "doi" not in upload
