"""The authors'-strength release (authors-1): its files name their release, others stay custom."""

from __future__ import annotations

import csv
import re
from dataclasses import replace
from pathlib import Path

import numpy as np

from windswarm.wind import release
from windswarm.wind.config import WindConfig

TIMES = np.arange(606) * 0.1


def test_a_field_of_the_authors_wind_names_its_release_and_carries_acdd():
    cfg = release.AUTHORS_WIND
    assert release.is_authors_release(cfg, 6) and not release.is_release(cfg, 6)
    attrs = release.custom_attrs(cfg, 6, TIMES)
    assert attrs["product_version"] == release.AUTHORS_VERSION
    assert attrs["id"] == f"windswarm-wind-{release.AUTHORS_VERSION}-006"
    assert attrs["data_card"].startswith("wind_data/authors/README.md")
    assert attrs["date_created"] == release.AUTHORS_DATE_CREATED
    # where the files come from is not a parameter of the flow
    assert release.is_authors_release(replace(cfg, source="fetch", url="http://x"), 59)
    assert attrs["time_coverage_duration"] == "PT60.5S"


def test_other_winds_are_custom_fields_not_a_release():
    near = replace(release.AUTHORS_WIND, forcing_rate=release.AUTHORS_WIND.forcing_rate + 0.1)
    for cfg, field in ((near, 6), (release.AUTHORS_WIND, 60), (WindConfig(), 6)):
        assert not release.is_authors_release(cfg, field)
    attrs = release.custom_attrs(near, 6, TIMES)
    assert attrs["product_version"].startswith("custom")
    assert "forcing_rate=" in attrs["source"]


def test_the_committed_index_is_the_authors_release_on_release_2s_seeds_and_split():
    root = Path(__file__).resolve().parents[2]
    ours = list(csv.DictReader((root / "wind_data/authors/index.csv").open()))
    two = list(csv.DictReader((root / "wind_data/index.csv").open()))
    assert [(r["id"], r["seed"], r["split"]) for r in ours] == [
        (r["id"], r["seed"], r["split"]) for r in two
    ]
    assert {float(r["forcing_rate_m2_s3"]) for r in ours} == {release.AUTHORS_WIND.forcing_rate}
    assert {float(r["scale"]) for r in ours} == {1.0}  # never rescaled
    assert max(float(r["max_speed_m_s"]) for r in ours) < release.AUTHORS_WIND.max_speed
    sums = (root / "wind_data/authors/SHA256SUMS").read_text()
    for r in ours:
        assert f"{r['sha256']}  wind_{int(r['id']):03d}.nc" in sums
    # the data card's first section: the target that builds the release exists
    card = (root / "wind_data/authors/README.md").read_text()
    assert card.split("\n## ", 2)[1].startswith("Get the winds in 3 commands")
    assert "snakemake --cores 2 study_winds" in card
    assert re.search(r"^    rule study_winds:", (root / "rules/studies.smk").read_text(), re.M)
