"""The wind sampler: exact at nodes, exact for linear fields, periodic, batched."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from windswarm.wind import WindBank, WindField
from windswarm.wind.sampler import WindGridError, WindQueryError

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


@pytest.mark.parametrize("dtype", [torch.float32, torch.float64])
def test_host_kernel_gives_the_torch_paths_bits(dtype):
    # a Python-float time takes the compiled host path, a tensor time the torch ops: the
    # same operations in the same order, so the same bits, at any position and frame
    rng = np.random.default_rng(6)
    bank = WindBank(rng.standard_normal((3, T, 3, N, N)), 0.0, DT, L, L, dtype=dtype)
    xy = torch.tensor(rng.uniform(-3 * L, 3 * L, (4, 50, 2)))
    fields = torch.tensor([2, 0, 1, 2])
    for t in (0.0, 0.05, 0.1, 0.2345, (T - 1) * DT):
        host = bank.sample(fields, t, xy)
        ref = bank.sample(fields, torch.full((4,), t, dtype=torch.float64), xy)
        assert host.dtype == ref.dtype == dtype and host.is_contiguous()
        assert torch.equal(host.view(-1), ref.view(-1))
        planes = bank.sample_host(fields.numpy(), t, xy.numpy().transpose(2, 0, 1))
        assert np.array_equal(planes.transpose(1, 2, 0), host.numpy())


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


# ---- bad queries: refused with a named error, in NumPy and torch alike (no NaN out)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_positions_are_refused_in_numpy_and_torch(bad):
    field = _random_field()
    x = np.array([1.0, bad, 2.0])
    with pytest.raises(WindQueryError, match=r"field 4: position x has 1 non-finite value\(s\)"):
        field.sample(0.1, x, 1.0)
    with pytest.raises(WindQueryError, match="position y"):
        field.sample(0.1, 1.0, x)
    xy = torch.ones(2, 3, 2, dtype=torch.float64)
    xy[1, 2, 0] = bad
    with pytest.raises(WindQueryError, match=r"positions xy have 1 non-finite .* at \(1, 2, 0\)"):
        field.sample_torch(torch.tensor(0.1), xy)
    bank = WindBank(field.data[None], 0.0, DT, L, L)
    with pytest.raises(WindQueryError, match="positions xy"):
        bank.sample(torch.tensor([0, 0]), torch.tensor([0.1, 0.2]), xy.float())


def test_non_finite_time_is_refused_in_numpy_and_torch():
    field = _random_field()
    # before: NumPy gave "IndexError: index -9223372036854775808", torch returned NaN
    with pytest.raises(WindQueryError, match="field 4: time t has 1 non-finite value"):
        field.sample(np.array([0.1, np.nan]), 1.0, 1.0)
    with pytest.raises(WindQueryError, match="time t has 1 non-finite"):
        field.sample_torch(torch.tensor(float("nan")), torch.ones(3, 2))
    bank = WindBank(np.stack([field.data] * 2), 0.0, DT, L, L)
    with pytest.raises(WindQueryError, match=r"time t has 1 non-finite value\(s\), first inf"):
        bank.sample(torch.tensor([0, 1]), torch.tensor([0.1, float("inf")]), torch.ones(2, 3, 2))


@pytest.mark.parametrize("index", [2, -1, 100])
def test_field_index_outside_the_bank_is_refused(index):
    field = _random_field()
    bank = WindBank(np.stack([field.data] * 2), 0.0, DT, L, L)
    message = rf"field_index {index} \(environment 1\) is outside 0 .. 1, the 2 field\(s\)"
    with pytest.raises(WindQueryError, match=message):
        bank.sample(torch.tensor([0, index]), torch.tensor(0.1), torch.ones(2, 3, 2))


def test_good_queries_still_pass_at_the_window_edges():
    field = _random_field()
    bank = WindBank(field.data[None], 0.0, DT, L, L, dtype=torch.float64)
    out = bank.sample(torch.tensor([0]), torch.tensor([(T - 1) * DT]), torch.zeros(1, 1, 2))
    assert out[0, 0, 0].item() == pytest.approx(field.data[-1, 0, 0, 0])
    assert np.isfinite(field.sample(0.0, -3 * L, 5 * L)[0])


# ---- bad files and file lists (real files on disk)


@pytest.fixture(scope="module")
def wind_20m(small_wind_config, tmp_path_factory):
    """A real fluidsim field on a 20 m domain, otherwise like the small fields."""
    from dataclasses import replace

    from windswarm.wind.dataset import field_path, write_field
    from windswarm.wind.generate import simulate_field

    cfg = replace(small_wind_config, domain_length=20.0)
    return write_field(simulate_field(cfg, 0), cfg, field_path(0, tmp_path_factory.mktemp("w20")))


def _rewrite(src, dst, change):
    from windswarm.wind import open_field

    with open_field(src) as ds:
        ds = change(ds.load())
    ds.to_netcdf(dst)
    return dst


def test_empty_file_list_is_refused():
    with pytest.raises(WindGridError, match=r"no wind file given \(empty list\)"):
        WindBank.from_files([])


def test_a_field_on_another_domain_is_refused(small_wind_dir, wind_20m):
    from windswarm.wind.dataset import field_path

    ten = field_path(0, small_wind_dir)
    with pytest.raises(WindGridError, match=rf"{wind_20m}: domain 20 m x 20 m instead of 10 m"):
        WindBank.from_files([ten, wind_20m])
    with pytest.raises(WindGridError, match=f"{ten}: domain 10 m x 10 m instead of 20 m"):
        WindBank.from_files([wind_20m, ten])
    with pytest.raises(WindGridError, match=f"{wind_20m}: domain 20 m x 20 m, expected 10 m"):
        WindBank.from_files([wind_20m], domain_length=10.0)
    # alone, a 20 m field is sampled as 20 m: a quarter-domain shift is not a period
    bank = WindBank.from_files([wind_20m])
    assert bank.lx == 20.0
    xy = torch.tensor([[[1.0, 2.0], [11.0, 2.0], [21.0, 2.0]]])
    out = bank.sample(torch.tensor([0]), torch.tensor(0.5), xy)
    assert not torch.allclose(out[0, 0], out[0, 1]) and torch.allclose(out[0, 0], out[0, 2])


def test_coordinates_that_are_not_the_periodic_grid_are_refused(small_wind_dir, tmp_path):
    from windswarm.wind.dataset import field_path

    src = field_path(1, small_wind_dir)
    # a seam node repeated (x from 0 to L inclusive): not the periodic layout
    n = 32
    seam = _rewrite(src, tmp_path / "wind_001.nc",
                    lambda ds: ds.assign_coords(x=np.linspace(0, L, n)))  # fmt: skip
    with pytest.raises(WindGridError, match=r"wind_001.nc: x coordinate \[0 .. 10\] m \(32 nodes\)"
                                            r" is not the periodic grid"):  # fmt: skip
        WindBank.from_files([seam])
    # the recorded domain says 20 m while the nodes span 10 m
    (tmp_path / "b").mkdir()
    relabelled = _rewrite(src, tmp_path / "b" / "wind_001.nc", lambda ds: ds.assign_attrs(
        domain_length_x_m=20.0))  # fmt: skip
    with pytest.raises(WindGridError, match="recorded 20 m domain"):
        WindField.open(relabelled)


def test_files_with_other_frames_or_non_finite_values_are_refused(small_wind_dir, tmp_path):
    from windswarm.wind.dataset import field_path

    first, src = field_path(0, small_wind_dir), field_path(2, small_wind_dir)
    short = _rewrite(src, tmp_path / "short.nc", lambda ds: ds.isel(time=slice(0, 40)))
    with pytest.raises(WindGridError, match=r"short.nc: frames \(40 from 0 s every 0.1 s\) "
                                            r"instead of \(86 from 0 s"):  # fmt: skip
        WindBank.from_files([first, short])

    def poison(ds):
        ds["v"][7, 3, 3] = np.nan
        return ds

    nan = _rewrite(src, tmp_path / "nan.nc", poison)
    with pytest.raises(WindGridError, match=r"nan.nc: variable v has non-finite values at frame 7"
                                            r" \(t = 0.7 s\)"):  # fmt: skip
        WindBank.from_files([first, nan])
