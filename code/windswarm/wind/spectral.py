"""Spectral operators on the periodic square grid (:mod:`windswarm.wind.spectral`)
===============================================================================

All functions work on real fields of shape (..., n, n) sampled at ``x_i = i L / n``
with NumPy's real FFT. Derivatives are exact for the represented Fourier modes,
so a velocity built from a vorticity here is divergence-free to round-off, and the
pressure solves the discrete Poisson equation to round-off.

:func:`kinetic_energy` and :func:`energy_spectrum` are the diagnostics of the data card and
``figures/wind_spectra.pdf``, public as ``windswarm.wind.kinetic_energy`` and
``windswarm.wind.energy_spectrum``.
"""

from __future__ import annotations

import numpy as np


def wavenumbers(n: int, length: float) -> tuple[np.ndarray, np.ndarray]:
    """Angular wavenumbers ``(kx, ky)`` in rad m-1, broadcastable to an ``rfft2`` array."""
    k = 2 * np.pi * np.fft.fftfreq(n, d=length / n)
    kr = 2 * np.pi * np.fft.rfftfreq(n, d=length / n)
    return kr[None, :], k[:, None]


def _drop_nyquist(f_hat: np.ndarray) -> np.ndarray:
    # the Nyquist mode has no well-defined derivative of a real field
    n = f_hat.shape[-2]
    f_hat = f_hat.copy()
    f_hat[..., n // 2, :] = 0
    f_hat[..., :, -1] = 0
    return f_hat


def truncate(field: np.ndarray, n_out: int) -> np.ndarray:
    """Fourier truncation of (..., n, n) to (..., n_out, n_out), n_out <= n, both even.

    Keeps the modes with ``|kx|, |ky| < n_out / 2``: the coarse field is the exact
    restriction of the fine one to those modes (no aliasing), so a divergence-free
    field stays divergence-free.
    """
    n = field.shape[-1]
    if n_out > n or n_out % 2 or n % 2:
        raise ValueError(f"cannot truncate a {n}-point grid to {n_out} points")
    f_hat = np.fft.rfft2(field)
    h = n_out // 2
    out = np.zeros(field.shape[:-2] + (n_out, h + 1), dtype=f_hat.dtype)
    out[..., :h, :h] = f_hat[..., :h, :h]
    out[..., h + 1 :, :h] = f_hat[..., n - h + 1 :, :h]
    out *= (n_out / n) ** 2
    return np.fft.irfft2(out, s=(n_out, n_out))


def velocity_from_vorticity(vorticity: np.ndarray, length: float) -> tuple[np.ndarray, np.ndarray]:
    """Zero-mean velocity (u, v) in m s-1 from vorticity (s-1): u = -dpsi/dy, v = dpsi/dx."""
    n = vorticity.shape[-1]
    kx, ky = wavenumbers(n, length)
    k2 = kx**2 + ky**2
    k2[0, 0] = 1.0
    psi_hat = _drop_nyquist(-np.fft.rfft2(vorticity) / k2)
    psi_hat[..., 0, 0] = 0
    u = np.fft.irfft2(-1j * ky * psi_hat, s=(n, n))
    v = np.fft.irfft2(1j * kx * psi_hat, s=(n, n))
    return u, v


def gradient(field: np.ndarray, length: float) -> tuple[np.ndarray, np.ndarray]:
    """Spectral (d/dx, d/dy) of a periodic field, per metre."""
    n = field.shape[-1]
    kx, ky = wavenumbers(n, length)
    f_hat = _drop_nyquist(np.fft.rfft2(field))
    return np.fft.irfft2(1j * kx * f_hat, s=(n, n)), np.fft.irfft2(1j * ky * f_hat, s=(n, n))


def divergence(u: np.ndarray, v: np.ndarray, length: float) -> np.ndarray:
    """Spectral du/dx + dv/dy, s-1."""
    return gradient(u, length)[0] + gradient(v, length)[1]


def vorticity(u: np.ndarray, v: np.ndarray, length: float) -> np.ndarray:
    """Spectral dv/dx - du/dy, s-1."""
    return gradient(v, length)[0] - gradient(u, length)[1]


def laplacian(field: np.ndarray, length: float) -> np.ndarray:
    """Spectral Laplacian of a periodic field, per square metre."""
    n = field.shape[-1]
    kx, ky = wavenumbers(n, length)
    return np.fft.irfft2(-(kx**2 + ky**2) * _drop_nyquist(np.fft.rfft2(field)), s=(n, n))


def _pad(f_hat: np.ndarray, n: int, m: int) -> np.ndarray:
    """Zero-pad an rfft2 array of an n-grid to an m-grid (m > n), keeping normalisation."""
    h = n // 2
    out = np.zeros(f_hat.shape[:-2] + (m, m // 2 + 1), dtype=f_hat.dtype)
    out[..., :h, : h + 1] = f_hat[..., :h, :]
    out[..., m - h :, : h + 1] = f_hat[..., n - h :, :]
    return out * (m / n) ** 2


def pressure_source(u: np.ndarray, v: np.ndarray, length: float) -> np.ndarray:
    """Right side of the kinematic pressure Poisson equation, 2 (u_x v_y - u_y v_x), s-2.

    The products are formed on a grid twice as fine, where they are exact for the
    band-limited velocity, and brought back by truncation: the result is the source's
    projection on the resolved modes, free of aliasing.
    """
    n = u.shape[-1]
    m = 2 * n
    kx, ky = wavenumbers(m, length)
    u_hat = _pad(_drop_nyquist(np.fft.rfft2(u)), n, m)
    v_hat = _pad(_drop_nyquist(np.fft.rfft2(v)), n, m)
    ux, uy, vx, vy = (np.fft.irfft2(1j * k * f, s=(m, m)) for f in (u_hat, v_hat) for k in (kx, ky))
    return truncate(2.0 * (ux * vy - uy * vx), n)


def pressure_from_velocity(
    u: np.ndarray, v: np.ndarray, length: float, density: float
) -> np.ndarray:
    """Static pressure of incompressible 2-D flow, Pa, with zero spatial mean.

    Solves lap(p / rho) = 2 (u_x v_y - u_y v_x) spectrally.
    """
    n = u.shape[-1]
    kx, ky = wavenumbers(n, length)
    k2 = kx**2 + ky**2
    k2[0, 0] = 1.0
    p_hat = _drop_nyquist(-np.fft.rfft2(pressure_source(u, v, length)) / k2)
    p_hat[..., 0, 0] = 0
    return density * np.fft.irfft2(p_hat, s=(n, n))


def kinetic_energy(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Mean kinetic energy per unit mass of (..., n, n) velocity fields, m2 s-2.

    ``mean((u**2 + v**2) / 2)`` over the last two axes (the grid), in float64; equal to
    ``energy_spectrum(u, v, L)[1].sum(-1) * 2 pi / L`` (Parseval).
    """
    u, v = np.asarray(u, dtype=np.float64), np.asarray(v, dtype=np.float64)
    return 0.5 * (u**2 + v**2).mean(axis=(-2, -1))


def energy_spectrum(u: np.ndarray, v: np.ndarray, length: float) -> tuple[np.ndarray, np.ndarray]:
    """Shell-summed kinetic energy spectrum of (..., n, n) velocity fields.

    Parameters
    ----------
    u, v : ndarray, shape (..., n, n)
        Velocity components on the periodic grid ``x_i = i L / n``, m s-1.
    length : float
        Side ``L`` of the periodic square, m.

    Returns
    -------
    k : ndarray, shape (n // 2 + 1,)
        Shell centres, rad m-1 (multiples of ``2 pi / L``, from 0).
    energy : ndarray, shape (..., n // 2 + 1)
        E(k), m3 s-2; ``energy.sum(-1) * 2 pi / L`` equals ``mean((u**2 + v**2) / 2)``.
    """
    n = u.shape[-1]
    u_hat = np.fft.rfft2(u) / n**2
    v_hat = np.fft.rfft2(v) / n**2
    density = 0.5 * (np.abs(u_hat) ** 2 + np.abs(v_hat) ** 2)
    density[..., 1 : (n + 1) // 2] *= 2  # rfft keeps one of each +-kx pair
    kx = np.fft.rfftfreq(n, d=1.0 / n)[None, :]
    ky = np.fft.fftfreq(n, d=1.0 / n)[:, None]
    shell = np.rint(np.hypot(kx, ky)).astype(int)
    dk = 2 * np.pi / length
    n_shells = n // 2 + 1
    flat = density.reshape(*density.shape[:-2], -1)
    index = np.broadcast_to(shell, density.shape[-2:]).ravel()
    keep = index < n_shells  # the corner modes beyond the last full shell
    energy = np.zeros((*density.shape[:-2], n_shells))
    for s in range(n_shells):
        energy[..., s] = flat[..., index == s].sum(-1)
    lost = flat[..., ~keep].sum(-1)
    energy[..., -1] += lost  # keeps the sum exact; shells past n/2 are incomplete anyway
    return np.arange(n_shells) * dk, energy / dk
