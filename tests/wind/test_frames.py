"""The PyTorch dataset of frame windows: layout, split, stride and step, values from the files."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from torch.utils.data import DataLoader

from windswarm.wind import WindFrames, energy_spectrum, kinetic_energy, open_field, split_ids
from windswarm.wind.dataset import field_path


def test_windows_are_t_c_h_w_tensors_of_the_split_read_from_the_files(synthetic_dir):
    frames = WindFrames(synthetic_dir, split="train", frames=3, stride=5, step=2)
    train = split_ids(synthetic_dir, "train")
    n_stored = 26  # conftest: 2.5 s of 0.1 s frames
    assert frames.per_field == (n_stored - 5) // 5 + 1
    assert len(frames) == len(train) * frames.per_field
    index = frames.per_field + 2  # the second field's third window
    item = frames[index]
    assert item.shape == (3, 3, 16, 16) and item.dtype == torch.float32
    field_id, stored = frames.window(index)
    assert field_id == train[1] and list(stored) == [10, 12, 14]
    np.testing.assert_allclose(frames.times(index), [1.0, 1.2, 1.4])
    with open_field(field_path(field_id, synthetic_dir)) as ds:
        for c, name in enumerate(("u", "v", "p")):
            np.testing.assert_array_equal(item[:, c].numpy(), ds[name].values[[10, 12, 14]])
    batch = next(iter(DataLoader(frames, batch_size=4, shuffle=False)))
    assert batch.shape == (4, 3, 3, 16, 16)
    test = WindFrames(synthetic_dir, split="test", frames=26, variables=("vorticity",))
    assert len(test) == len(split_ids(synthetic_dir, "test")) and test[0].shape == (26, 1, 16, 16)
    frames.close()


def test_a_window_longer_than_the_field_or_a_bad_option_is_refused(synthetic_dir):
    with pytest.raises(ValueError, match="spans 27 stored frames; .*wind_000.nc has 26"):
        WindFrames(synthetic_dir, frames=27)
    with pytest.raises(ValueError, match="stride must be a positive integer, got 0"):
        WindFrames(synthetic_dir, stride=0)
    with pytest.raises(ValueError, match=r"no variable\(s\) \['w'\]"):
        WindFrames(synthetic_dir, variables=("u", "w"))
    with pytest.raises(IndexError, match="window 400 outside"):
        WindFrames(synthetic_dir)[400]


def test_kinetic_energy_is_the_spectrums_sum(synthetic_dir):
    with open_field(field_path(0, synthetic_dir)) as ds:
        u, v, length = ds["u"].values, ds["v"].values, float(ds.attrs["domain_length_x_m"])
    k, spectrum = energy_spectrum(u, v, length)
    # Parseval, to the float32 FFT of the stored values
    np.testing.assert_allclose(spectrum.sum(-1) * k[1], kinetic_energy(u, v), rtol=1e-6)
    assert kinetic_energy(u, v).shape == (u.shape[0],) and (kinetic_energy(u, v) > 0).all()
