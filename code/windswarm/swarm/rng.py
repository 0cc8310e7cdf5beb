"""Random generators on the right device (:mod:`windswarm.swarm.rng`)
===================================================================

Every random draw of the package fills a tensor on some device, and a ``torch.Generator``
only fills tensors on its own device type: a CPU generator handed to ``randn(...,
device="cuda")`` fails with "Expected a 'cuda' device type for generator". So every
generator is built here, on the device of the tensors it will fill, and every sampling
function checks the match first, with an error that says which draw is at fault.

.. autosummary::

   make_generator          a seeded generator on a device
   check_generator         raise GeneratorDeviceError unless a generator fits a device
   GeneratorDeviceError    the error
"""

from __future__ import annotations

import torch


class GeneratorDeviceError(RuntimeError):
    """A generator is used to fill a tensor on another device type."""


def make_generator(seed: int, device: str | torch.device = "cpu") -> torch.Generator:
    """A ``torch.Generator`` on ``device`` (its type: ``cuda:1`` gives a ``cuda`` one), seeded.

    Parameters
    ----------
    seed : int
        Seed of the stream.
    device : str or torch.device
        Where the tensors it fills live.
    """
    device = torch.device(device)
    if device.type == "meta":
        raise GeneratorDeviceError("no generator exists on the 'meta' device; draw without one")
    return torch.Generator(device=device).manual_seed(int(seed))


def check_generator(
    generator: torch.Generator | None, device: str | torch.device, what: str
) -> None:
    """Raise :class:`GeneratorDeviceError` if ``generator`` cannot fill tensors on ``device``.

    Parameters
    ----------
    generator : torch.Generator or None
        None (torch's default generator of that device) always fits.
    device : str or torch.device
        Device of the tensor the draw fills.
    what : str
        The draw, for the message (e.g. ``"Actor.get_action exploration noise"``).
    """
    if generator is None:
        return
    device = torch.device(device)
    if generator.device.type != device.type:
        raise GeneratorDeviceError(
            f"{what}: the generator is on {generator.device}, the tensor it fills on {device}; "
            "build generators with windswarm.swarm.rng.make_generator(seed, device)"
        )
