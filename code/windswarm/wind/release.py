"""Provenance of a wind dataset release (:mod:`windswarm.wind.release`)
=====================================================================

Every wind file records which release of the dataset it belongs to, the windswarm
version and commit that wrote it, when, and where its data card is. These attributes
are part of the file's bytes, and ``SHA256SUMS`` pins those bytes, so they must not
depend on the machine, the wall clock or the checkout (a shallow CI clone, a tarball):
they are constants here, changed only when a new release of the dataset is cut.

Cutting a release: change the generator, commit it (commit A), then set
``WINDSWARM_COMMIT`` to A, bump ``DATASET_VERSION`` and ``DATE_CREATED`` and commit
(commit B); generate the canonical files from B. The files then name A, whose
generator code is B's but for these constants.

.. autosummary::

   provenance_attrs
"""

from __future__ import annotations

DATASET_VERSION = "2"
"""Release of the wind dataset (ACDD ``product_version``)."""
DATE_CREATED = "2026-12-14"
"""Date the release's canonical files were generated (ACDD ``date_created``, ISO 8601)."""
WINDSWARM_VERSION = "0.1.0"
"""windswarm package version that generated the release."""
WINDSWARM_COMMIT = "2feb771317c47953553c11cbb929eb8e55eda867"
"""git commit of the generator code of the release (see the module docstring)."""
DATA_CARD = "wind_data/README.md in the windswarm repository"
"""Where the dataset is described: units, generation, split, statistics, limits."""


def provenance_attrs() -> dict[str, str]:
    """Global attributes of a wind file that trace it to its release (strings only)."""
    return {
        "date_created": DATE_CREATED,
        "product_version": DATASET_VERSION,
        "windswarm_version": WINDSWARM_VERSION,
        "windswarm_commit": WINDSWARM_COMMIT,
        "data_card": DATA_CARD,
    }
