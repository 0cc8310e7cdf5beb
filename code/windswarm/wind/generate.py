"""Simulating wind fields with fluidsim (:mod:`windswarm.wind.generate`)
======================================================================

One field is a run of fluidsim's ``ns2d`` solver (pseudo-spectral 2-D incompressible
Navier-Stokes in vorticity form, RK4, fixed time step so frames land exactly every
``frame_period``) on a periodic square, read in physical units (m, s, m s-1):

1. numpy's global generator is seeded with the field's seed before ``Simul`` is built
   (fluidsim's ``tcrandom`` forcing draws its seeds from it), and the initial vorticity
   is a seeded random field given ``in_script`` (fluidsim's own ``noise`` initial field
   reseeds itself with 42, so every run would be the same);
2. after ``spinup`` seconds, every frame's vorticity is truncated to the stored grid,
   where velocity, vorticity, static pressure and Re are computed spectrally;
3. if the maximum speed of the run exceeds ``max_speed``, the field is simulated again
   under the Navier-Stokes similarity u -> c u, t -> t / c, nu -> c nu (forcing rate
   c**3, initial vorticity c, forcing correlation time 1 / c), so the stored field is a
   Navier-Stokes solution of its own parameters, not a rescaled copy.

Raw fluidsim output goes to a temporary folder that is removed afterwards.

A file records every parameter of its field (``param_*``, the effective ones after a
rescaling, and ``similarity_scale``): :func:`config_of_file` recovers the profile's wind
section from them, so ``windswarm generate-wind --like wind_006.nc`` regenerates the field.

.. autosummary::

   simulate_field
   config_of_file
   FieldResult
"""

from __future__ import annotations

import contextlib
import logging
import os
import shutil
import tempfile
import time as wallclock
from dataclasses import dataclass, field, replace

import numpy as np

from windswarm.wind import spectral
from windswarm.wind.config import AIR_DENSITY, AIR_DYNAMIC_VISCOSITY, WindConfig

log = logging.getLogger(__name__)
SOURCE_KEYS = ("source", "url")  # WindConfig keys that are not recorded in the files


@dataclass
class FieldResult:
    """A simulated field on the stored grid; arrays are (time, y, x) float32."""

    field_id: int
    seed: int
    time: np.ndarray
    u: np.ndarray
    v: np.ndarray
    p: np.ndarray
    vorticity: np.ndarray
    reynolds_number: np.ndarray
    scale: float
    """Similarity factor c applied to the base parameters (1.0 when not rescaled)."""
    params: dict = field(default_factory=dict)
    """Effective simulation parameters (after rescaling)."""
    wall_seconds: float = 0.0
    attempts: int = 1


def initial_vorticity(cfg: WindConfig, seed: int, n: int) -> np.ndarray:
    """Seeded random vorticity (s-1) on an n-grid with rms speed ``cfg.init_rms_speed``.

    Energy spectrum E(k) ~ k**4 exp(-2 (k / k0)**2), peaked at k0 = init_peak_wavenumber
    (units of 2 pi / L), with uniformly random phases.
    """
    rng = np.random.default_rng(np.random.SeedSequence([seed, 1]))
    kx, ky = spectral.wavenumbers(n, cfg.domain_length)
    kmag = np.sqrt(kx**2 + ky**2)
    k = kmag / (2 * np.pi / cfg.domain_length)
    # |w_hat|^2 ~ k^2 E(k) / (2 pi k): vorticity of a field with energy spectrum E
    energy = k**4 * np.exp(-2 * (k / cfg.init_peak_wavenumber) ** 2)
    amplitude = kmag * np.sqrt(energy / np.maximum(k, 1.0))
    w_hat = amplitude * np.exp(2j * np.pi * rng.random(amplitude.shape))
    w_hat[0, 0] = 0
    w_hat[n // 2, :] = 0
    w_hat[:, -1] = 0
    w = np.fft.irfft2(w_hat, s=(n, n))
    u, v = spectral.velocity_from_vorticity(w, cfg.domain_length)
    return w * (cfg.init_rms_speed / np.sqrt(np.mean(u**2 + v**2)))


def fluidsim_params(cfg: WindConfig, scale: float, workdir: str):
    """fluidsim ``ns2d`` parameters of a run under similarity factor ``scale``."""
    from fluidsim.solvers.ns2d.solver import Simul

    params = Simul.create_default_params()
    params.short_name_type_run = "windswarm"
    params.output.sub_directory = os.path.basename(workdir)
    params.output.HAS_TO_SAVE = False
    params.output.ONLINE_PLOT_OK = False
    params.output.periods_print.print_stdout = 0
    params.oper.nx = params.oper.ny = cfg.sim_grid
    params.oper.Lx = params.oper.Ly = cfg.domain_length
    params.oper.coef_dealiasing = 2.0 / 3.0
    k_dealias = params.oper.coef_dealiasing * np.pi * cfg.sim_grid / cfg.domain_length
    params.nu_2 = scale * cfg.viscosity
    params.nu_8 = scale * cfg.hyperviscosity_coef * cfg.max_speed / k_dealias**7
    params.init_fields.type = "in_script"
    params.forcing.enable = True
    params.forcing.type = cfg.forcing_type
    params.forcing.key_forced = "rot_fft"
    params.forcing.nkmin_forcing = cfg.forcing_nkmin
    params.forcing.nkmax_forcing = cfg.forcing_nkmax
    params.forcing.forcing_rate = scale**3 * cfg.forcing_rate
    params.forcing.tcrandom.time_correlation = cfg.forcing_time_correlation / scale
    params.time_stepping.USE_CFL = False
    params.time_stepping.deltat0 = cfg.frame_period / cfg.steps_per_frame
    params.time_stepping.USE_T_END = False
    params.time_stepping.it_end = 10**9
    return params


FFTW_FLAGS_ENV = "WINDSWARM_FFTW_EXTRA_FLAGS"
"""Extra FFTW planner flags (comma-separated), e.g. ``FFTW_UNALIGNED``: FFTW then takes no
SIMD codelets and rounds like a CPU with other vector units. Used to emulate other hardware
in the reproducibility tests and measurements (docs/wind_verification.md); unset in production."""
_EMULATION_FLAGS = ("FFTW_UNALIGNED", "FFTW_DESTROY_INPUT", "FFTW_CONSERVE_MEMORY")


def extra_fftw_flags() -> tuple[str, ...]:
    """The flags of ``$WINDSWARM_FFTW_EXTRA_FLAGS``; ValueError naming a flag that is not allowed.

    Only flags that keep the plan a deterministic function of the sizes are accepted
    (no FFTW_MEASURE / PATIENT, which time candidate algorithms).
    """
    text = os.environ.get(FFTW_FLAGS_ENV, "")
    flags = tuple(f.strip() for f in text.split(",") if f.strip())
    bad = [f for f in flags if f not in _EMULATION_FLAGS]
    if bad:
        raise ValueError(
            f"${FFTW_FLAGS_ENV}: {', '.join(bad)} not allowed (choose from {_EMULATION_FLAGS})"
        )
    return flags


@contextlib.contextmanager
def _deterministic_fftw():
    """Make pyfftw plan with FFTW_ESTIMATE while fluidsim builds its operators.

    pyfftw's default, FFTW_MEASURE, picks the fastest algorithm by timing it, so two runs
    of one seed can round differently, and turbulence amplifies the last bit into a
    different field. ESTIMATE plans are a deterministic function of the sizes.
    """
    import pyfftw

    original = pyfftw.FFTW
    flags = ("FFTW_ESTIMATE", *extra_fftw_flags())

    def estimate(*args, **kwargs):
        kwargs["flags"] = flags
        kwargs["threads"] = 1
        return original(*args, **kwargs)

    pyfftw.FFTW = estimate
    try:
        yield
    finally:
        pyfftw.FFTW = original


WORKDIR_PREFIX = "windswarm-fluidsim-"
"""Prefix of a run's temporary fluidsim folder, followed by the pid of its process."""


def pid_alive(pid: int) -> bool:
    """Whether process ``pid`` runs (on this machine)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's process
        return True
    return True


def remove_stale_workdirs(root: str | None = None) -> list[str]:
    """Remove the fluidsim folders of runs whose process is gone (killed, SIGKILL, power cut).

    A SIGTERM removes its own folder (``windswarm generate-wind`` turns it into SystemExit);
    this cleans what a harder kill leaves. Returns the removed paths.
    """
    root = root or tempfile.gettempdir()
    removed = []
    for entry in os.scandir(root):
        rest = entry.name[len(WORKDIR_PREFIX) :]
        pid = rest.split("-", 1)[0]
        if entry.name.startswith(WORKDIR_PREFIX) and pid.isdigit() and entry.is_dir():
            if not pid_alive(int(pid)):
                shutil.rmtree(entry.path, ignore_errors=True)
                removed.append(entry.path)
    return removed


def _run(cfg: WindConfig, seed: int, scale: float) -> dict[str, np.ndarray]:
    """One fluidsim run; returns the stored-grid frames of the window and the run's max speed."""
    remove_stale_workdirs()
    workdir = tempfile.mkdtemp(prefix=f"{WORKDIR_PREFIX}{os.getpid()}-")
    previous = os.environ.get("FLUIDSIM_PATH")
    os.environ["FLUIDSIM_PATH"] = workdir
    try:
        import fluidsim  # noqa: F401  (reads FLUIDSIM_PATH at run creation)
        from fluidsim.solvers.ns2d.solver import Simul

        params = fluidsim_params(cfg, scale, workdir)
        np.random.seed(seed)  # noqa: NPY002  (fluidsim's forcing seeds itself from numpy's global RNG)
        with _deterministic_fftw():
            sim = Simul(params)
        rot0 = scale * initial_vorticity(cfg, seed, cfg.sim_grid)
        sim.state.init_statespect_from(rot_fft=sim.oper.fft2(rot0))
        stepping = sim.time_stepping
        stepping.prepare_main_loop()

        n_spin = int(round(cfg.spinup / cfg.frame_period))
        n_total = n_spin + cfg.n_frames
        frames, run_max = [], 0.0
        started = wallclock.perf_counter()
        for k in range(n_total):
            if k and k % 100 == 0:
                rate = k * cfg.frame_period / (wallclock.perf_counter() - started)
                log.info(
                    "seed %d: t = %.1f / %.1f s simulated, %.2f sim-s per wall-s, ETA %.0f s",
                    seed,
                    k * cfg.frame_period,
                    (n_total - 1) * cfg.frame_period,
                    rate,
                    (n_total - k) * cfg.frame_period / rate,
                )
            if k > 0:
                for _ in range(cfg.steps_per_frame):
                    stepping.one_time_step()
            rot = sim.oper.ifft2(sim.state.get_var("rot_fft"))
            if not np.all(np.isfinite(rot)):
                raise FloatingPointError(
                    f"fluidsim run (seed {seed}, scale {scale:.4f}) blew up at "
                    f"t = {stepping.t:.2f} s; lower forcing_rate or raise steps_per_frame"
                )
            w = spectral.truncate(rot, cfg.store_grid)
            # a forced k = 0 mode (nkmin_forcing = 0) is a uniform vorticity that no periodic
            # velocity carries; drop it so that the stored vorticity is the curl of u, v
            w -= w.mean()
            u, v = spectral.velocity_from_vorticity(w, cfg.domain_length)
            run_max = max(run_max, float(np.sqrt(u**2 + v**2).max()))
            if k >= n_spin:
                frames.append(w)
        stepping.finalize_main_loop()
        return {"vorticity": np.stack(frames), "run_max": run_max}
    finally:
        if previous is None:
            os.environ.pop("FLUIDSIM_PATH", None)
        else:
            os.environ["FLUIDSIM_PATH"] = previous
        shutil.rmtree(workdir, ignore_errors=True)


def simulate_field(cfg: WindConfig, field_id: int, max_attempts: int = 4) -> FieldResult:
    """Simulate field ``field_id`` of the dataset described by ``cfg``.

    Returns
    -------
    FieldResult
        u, v (m s-1), p (Pa, static pressure of the flow with rho = 1.184 kg m-3 and zero
        spatial mean), vorticity (s-1) and Re(t) on the stored grid, for episode times
        0 .. window + margin (s).
    """
    seed = cfg.field_seed(field_id)
    start = wallclock.perf_counter()
    scale = 1.0
    for attempt in range(1, max_attempts + 1):
        run = _run(cfg, seed, scale)
        w = run["vorticity"]
        u, v = spectral.velocity_from_vorticity(w, cfg.domain_length)
        speed = np.sqrt(u**2 + v**2)
        window_max = float(speed.max())
        log.info(
            "field %d attempt %d: scale %.4f, max speed %.2f m/s in the window, %.2f in the run",
            field_id,
            attempt,
            scale,
            window_max,
            run["run_max"],
        )
        if window_max <= cfg.max_speed:
            break
        scale *= cfg.rescale_safety * cfg.max_speed / run["run_max"]
    else:
        raise RuntimeError(
            f"field {field_id}: max speed {window_max:.2f} m/s still above {cfg.max_speed} m/s "
            f"after {max_attempts} similarity rescalings"
        )
    p = spectral.pressure_from_velocity(u, v, cfg.domain_length, AIR_DENSITY)
    mean_speed = speed.mean(axis=(-2, -1))
    reynolds = AIR_DENSITY * mean_speed * cfg.domain_length / AIR_DYNAMIC_VISCOSITY
    time = np.round(np.arange(cfg.n_frames) * cfg.frame_period, 10)
    effective = replace(
        cfg,
        viscosity=scale * cfg.viscosity,
        forcing_rate=scale**3 * cfg.forcing_rate,
        forcing_time_correlation=cfg.forcing_time_correlation / scale,
        init_rms_speed=scale * cfg.init_rms_speed,
    )
    f32 = np.float32
    return FieldResult(
        field_id=field_id,
        seed=seed,
        time=time,
        u=u.astype(f32),
        v=v.astype(f32),
        p=p.astype(f32),
        vorticity=w.astype(f32),
        reynolds_number=reynolds.astype(f32),
        scale=scale,
        # where the files come from (generate or fetch) is no parameter of the flow
        params={k: v for k, v in effective.__dict__.items() if k not in SOURCE_KEYS},
        wall_seconds=wallclock.perf_counter() - start,
        attempts=attempt,
    )


# similarity map of simulate_field: base value -> recorded (effective) value under scale c
_SCALED = {
    "viscosity": lambda x, c: c * x,
    "forcing_rate": lambda x, c: c**3 * x,
    "forcing_time_correlation": lambda x, c: x / c,
    "init_rms_speed": lambda x, c: c * x,
}


def _unscale(key: str, recorded: float, scale: float, default: float) -> float | None:
    """The base value whose effective value under ``scale`` is ``recorded``, bit for bit.

    Inverting in floating point may land an ulp or two away, and a contracting map has
    several preimages: candidates within 8 ulps that map exactly, the profile default
    first, else the shortest decimal (profiles are written in decimals).
    """
    forward = _SCALED[key]
    guess = {
        "viscosity": recorded / scale,
        "forcing_rate": recorded / scale**3,
        "forcing_time_correlation": recorded * scale,
        "init_rms_speed": recorded / scale,
    }[key]
    candidates, x = [], guess
    for _ in range(8):
        x = np.nextafter(x, -np.inf)
    for _ in range(17):
        if forward(float(x), scale) == recorded:
            candidates.append(float(x))
        x = np.nextafter(x, np.inf)
    if not candidates:
        return None
    if default in candidates:
        return default
    return min(candidates, key=lambda v: len(repr(v)))


def config_of_file(path) -> tuple[WindConfig, int]:
    """The wind section and field id that made the file at ``path``, from its attributes.

    Returns
    -------
    WindConfig, int
        The base parameters (before the similarity rescaling that ``simulate_field`` does
        again) and the field id; ``simulate_field(cfg, id)`` regenerates the field.

    Raises
    ------
    WindFileError
        Naming the file: a missing ``param_*`` attribute, a recorded seed that the
        recovered parameters do not give, or a rescaled value with no exact base value.
    """
    from dataclasses import fields

    from windswarm.wind.dataset import WindFileError, open_field

    with open_field(path) as ds:
        attrs = dict(ds.attrs)
    names = [f.name for f in fields(WindConfig) if f.name not in SOURCE_KEYS]
    missing = [n for n in names if f"param_{n}" not in attrs]
    if missing or "similarity_scale" not in attrs or "field_id" not in attrs:
        raise WindFileError(
            f"{path}: cannot regenerate: attribute(s) "
            f"{', '.join(f'param_{n}' for n in missing) or 'similarity_scale/field_id'} missing"
        )
    defaults = WindConfig()
    values = {}
    for f in fields(WindConfig):
        if f.name in SOURCE_KEYS:
            continue
        value = attrs[f"param_{f.name}"]
        value = type(getattr(defaults, f.name))(value.item() if hasattr(value, "item") else value)
        values[f.name] = value
    scale = float(attrs["similarity_scale"])
    if scale != 1.0:
        for key in _SCALED:
            base = _unscale(key, values[key], scale, getattr(defaults, key))
            if base is None:
                raise WindFileError(
                    f"{path}: cannot regenerate: no {key} gives the recorded "
                    f"{values[key]!r} under similarity scale {scale!r}"
                )
            values[key] = base
    cfg = WindConfig(**values)
    field_id = int(attrs["field_id"])
    if cfg.field_seed(field_id) != int(attrs["seed"]):
        raise WindFileError(
            f"{path}: cannot regenerate: root seed {cfg.seed} and id {field_id} give seed "
            f"{cfg.field_seed(field_id)}, the file records {attrs['seed']}"
        )
    return cfg, field_id
