"""Typed configuration of the wind stage (:mod:`windswarm.wind.config`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

AIR_DENSITY = 1.184  # kg m-3, the paper's rho
AIR_DYNAMIC_VISCOSITY = 1.81e-5  # Pa s, the authors' mu for Re(t)


@dataclass(frozen=True)
class WindConfig:
    """Parameters of the wind dataset; each is recorded in every file's attributes."""

    seed: int = 0
    """Root seed; field i uses the seed derived from (seed, i) by :meth:`field_seed`."""
    n_fields: int = 60
    """Number of fields (ids 0 .. n_fields - 1)."""
    n_test: int = 10
    """Fields held out for testing, drawn by id from the root seed."""
    domain_length: float = 10.0
    """Side of the square periodic domain, m."""
    sim_grid: int = 128
    """fluidsim grid points per side."""
    store_grid: int = 64
    """Stored grid points per side (spectral truncation of the simulated field)."""
    spinup: float = 15.0
    """Simulated time before the stored window, s."""
    window: float = 60.0
    """Episode window, s (stored time runs 0 .. window + margin)."""
    margin: float = 0.5
    """Extra stored time after the window for time interpolation, s."""
    frame_period: float = 0.1
    """Time between stored frames, s."""
    steps_per_frame: int = 16
    """Fixed RK4 time steps per frame (dt = frame_period / steps_per_frame)."""
    forcing_type: str = "tcrandom_anisotropic"
    """fluidsim forcing type (code-as-run: tcrandom_anisotropic)."""
    forcing_nkmin: int = 0
    """Smallest forced wavenumber, in units of 2 pi / domain_length."""
    forcing_nkmax: int = 2
    """Largest forced wavenumber, in units of 2 pi / domain_length."""
    forcing_rate: float = 0.25
    """Energy injection rate of the forcing, m2 s-3."""
    forcing_time_correlation: float = 1.0
    """Time between independent random forcing patterns, s."""
    init_rms_speed: float = 2.0
    """Root-mean-square speed of the seeded random initial field, m s-1."""
    init_peak_wavenumber: float = 3.0
    """Peak of the initial energy spectrum, in units of 2 pi / domain_length."""
    viscosity: float = AIR_DYNAMIC_VISCOSITY / AIR_DENSITY
    """Kinematic viscosity nu_2, m2 s-1 (air: mu / rho)."""
    hyperviscosity_coef: float = 1.0
    """nu_8 = coef * max_speed / k_d**7: at the dealiasing wavenumber k_d the
    hyperviscous damping rate equals the advection rate of the bound speed."""
    max_speed: float = 15.0
    """Bound on the wind speed over the stored window, m s-1."""
    rescale_safety: float = 0.97
    """A field above the bound is re-simulated with u -> c u, c = safety * bound / max."""
    compression_level: int = 4
    """zlib level of the netCDF variables (1-9)."""
    source: str = "generate"
    """Where the wind stage gets the files: ``generate`` (fluidsim) or ``fetch`` (download the
    canonical files from ``url`` and check them against the committed SHA256SUMS)."""
    url: str = ""
    """Base URL of a wind release for ``source: fetch`` (the canonical one is not published
    yet; empty: none)."""

    def __post_init__(self) -> None:
        checks = [
            (self.n_test < self.n_fields, f"wind.n_test: {self.n_test} must be below n_fields"),
            (self.store_grid <= self.sim_grid,
             f"wind.store_grid: {self.store_grid} exceeds sim_grid {self.sim_grid}"),
            (self.sim_grid % 2 == 0 and self.store_grid % 2 == 0,
             f"wind grids must be even (sim_grid {self.sim_grid}, store_grid {self.store_grid})"),
            (self.forcing_nkmin <= self.forcing_nkmax,
             f"wind.forcing_nkmin: {self.forcing_nkmin} exceeds forcing_nkmax"),
            (abs(self.spinup / self.frame_period - round(self.spinup / self.frame_period)) < 1e-9,
             f"wind.spinup: {self.spinup} s is not a multiple of frame_period"),
            (self.source in ("generate", "fetch"),
             f"wind.source: {self.source!r} is neither 'generate' nor 'fetch'"),
            (self.source != "fetch" or bool(self.url),
             "wind.source: fetch needs wind.url (the canonical release is not published yet)"),
        ]  # fmt: skip
        for ok, message in checks:
            if not ok:
                from windswarm.config import ConfigError  # jsonschema, yaml: only on failure

                raise ConfigError(message)

    def field_seed(self, field_id: int) -> int:
        """Seed of field ``field_id``: a 31-bit integer drawn from (seed, field_id)."""
        state = np.random.SeedSequence([self.seed, field_id]).generate_state(1)[0]
        return int(state) & 0x7FFFFFFF

    def test_ids(self) -> list[int]:
        """Ids of the test fields, drawn without replacement from the root seed."""
        rng = np.random.default_rng(np.random.SeedSequence([self.seed, 2**20]))
        return sorted(int(i) for i in rng.choice(self.n_fields, self.n_test, replace=False))

    def split_of(self, field_id: int) -> str:
        return "test" if field_id in self.test_ids() else "train"

    @property
    def n_frames(self) -> int:
        """Frames stored per field (times 0, frame_period, ..., window + margin)."""
        return int(round((self.window + self.margin) / self.frame_period)) + 1
