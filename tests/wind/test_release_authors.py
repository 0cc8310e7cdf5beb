"""The authors'-strength release (authors-1): its files name their release, others stay custom."""

from __future__ import annotations

from dataclasses import replace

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
