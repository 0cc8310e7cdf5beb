"""The wind sampler: exact at nodes, exact for linear fields, periodic, batched."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from windswarm.wind import WindBank, WindField

L, N, T, DT = 10.0, 16, 5, 0.1


def _random_field(seed=0):
    rng = np.random.default_rng(seed)
    return WindField(rng.standard_normal((T, 3, N, N)), t0=0.0, dt=DT, lx=L, ly=L, field_id=4)


def test_sampler_is_exact_at_grid_nodes():
    field = _random_field()
    k, j, i = np.meshgrid(np.arange(T), np.arange(N), np.arange(N), indexing="ij")
    u, v, p = field.sample(k * DT, i * L / N, j * L / N)
    np.testing.assert_allclose(u, field.data[:, 0], atol=1e-12)
    np.testing.assert_allclose(p, field.data[:, 2], atol=1e-12)
    xy = torch.tensor(np.stack([i[2] * L / N, j[2] * L / N], -1), dtype=torch.float32)
    out = field.sample_torch(torch.tensor(2 * DT), xy)
    np.testing.assert_allclose(out[..., 1].numpy(), field.data[2, 1], atol=1e-5)


def test_sampler_is_exact_for_fields_linear_between_nodes():
    # bilinear in space and linear in time: interpolation must reproduce it exactly
    a, b, c, d = 0.7, -1.3, 2.1, 0.4
    k, j, i = np.meshgrid(np.arange(T), np.arange(N), np.arange(N), indexing="ij")
    values = a * i + b * j + c * k + d * i * j
    data = np.repeat(values[:, None], 3, axis=1)
    field = WindField(data, 0.0, DT, L, L)
    rng = np.random.default_rng(1)
    gx, gy, gt = rng.uniform(0, N - 1, 200), rng.uniform(0, N - 1, 200), rng.uniform(0, T - 1, 200)
    u, _, _ = field.sample(gt * DT, gx * L / N, gy * L / N)
    np.testing.assert_allclose(u, a * gx + b * gy + c * gt + d * gx * gy, atol=1e-9)


def test_sampler_is_periodic():
    field = _random_field(2)
    rng = np.random.default_rng(3)
    x, y, t = rng.uniform(0, L, 50), rng.uniform(0, L, 50), rng.uniform(0, (T - 1) * DT, 50)
    base = field.sample(t, x, y)
    for shift_x, shift_y in ((L, 0), (0, -L), (3 * L, 2 * L)):
        shifted = field.sample(t, x + shift_x, y + shift_y)
        for ref, got in zip(base, shifted, strict=True):
            np.testing.assert_allclose(got, ref, atol=1e-9)
    # across the seam the interpolation joins the last node to the first
    u_seam, _, _ = field.sample(0.0, L - 0.5 * L / N, 0.0)
    assert u_seam == pytest.approx(0.5 * (field.data[0, 0, 0, -1] + field.data[0, 0, 0, 0]))


def test_numpy_and_torch_samplers_agree():
    field = _random_field(4)
    rng = np.random.default_rng(5)
    xy = rng.uniform(-L, 2 * L, (7, 2))
    u, v, p = field.sample(0.23, xy[:, 0], xy[:, 1])
    out = field.sample_torch(torch.tensor(0.23, dtype=torch.float64),
                             torch.tensor(xy, dtype=torch.float64))  # fmt: skip
    np.testing.assert_allclose(out.numpy(), np.stack([u, v, p], -1), atol=1e-5)


def test_bank_samples_each_environment_in_its_own_field_and_time():
    fields = [_random_field(s) for s in range(3)]
    bank = WindBank(np.stack([f.data for f in fields]), 0.0, DT, L, L, dtype=torch.float64)
    rng = np.random.default_rng(6)
    xy = rng.uniform(0, L, (4, 9, 2))
    t = np.array([0.0, 0.15, 0.31, 0.4])
    which = np.array([2, 0, 1, 2])
    out = bank.sample(torch.tensor(which), torch.tensor(t), torch.tensor(xy)).numpy()
    for e in range(4):
        u, v, p = fields[which[e]].sample(t[e], xy[e, :, 0], xy[e, :, 1])
        np.testing.assert_allclose(out[e], np.stack([u, v, p], -1), atol=1e-12)


def test_time_outside_the_window_is_an_error_naming_the_window():
    field = _random_field()
    with pytest.raises(ValueError, match=r"outside the stored window \[0, 0.4\] s"):
        field.sample(0.5, 1.0, 1.0)
    bank = WindBank(field.data[None], 0.0, DT, L, L)
    with pytest.raises(ValueError, match="window"):
        bank.sample(torch.tensor([0]), torch.tensor([-0.2]), torch.zeros(1, 2, 2))


def test_bank_loads_real_files(small_wind_dir):
    from windswarm.wind.dataset import field_path

    bank = WindBank.from_files([field_path(i, small_wind_dir) for i in (0, 2)])
    assert bank.ids == [0, 2] and bank.num_fields == 2
    field = WindField.open(2, data_dir=small_wind_dir)
    xy = torch.rand(1, 5, 2) * 10
    out = bank.sample(torch.tensor([1]), torch.tensor([1.25]), xy)
    u, v, p = field.sample(1.25, xy[0, :, 0].numpy(), xy[0, :, 1].numpy())
    np.testing.assert_allclose(out[0].numpy(), np.stack([u, v, p], -1), atol=1e-4)
