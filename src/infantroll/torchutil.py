"""Small torch helpers shared by the environments and the trainers."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

import numpy as np
import torch


def host(x: torch.Tensor) -> np.ndarray:
    """A numpy copy of ``x`` for the host (state files, SB3, decisions made in Python).

    A fresh array on every device: on the CPU ``.numpy()`` alone would share the tensor's
    memory.
    """
    return x.detach().cpu().numpy().copy()


@contextmanager
def distribution_checks_off() -> Iterator[None]:
    """torch.distributions' argument checks off, restored afterwards.

    They only raise on bad input; without them the policy's forward passes cost ~10 %
    less and give the same numbers.
    """
    validate = torch.distributions.Distribution._validate_args
    torch.distributions.Distribution.set_default_validate_args(False)
    try:
        yield
    finally:
        torch.distributions.Distribution.set_default_validate_args(validate)
