import numpy as np
import torch

from infantroll.torchutil import distribution_checks_off, host


def test_host_is_a_copy_that_shares_no_memory_with_the_tensor():
    x = torch.arange(4.0, requires_grad=True)
    got = host(x * 1)
    assert isinstance(got, np.ndarray) and np.array_equal(got, [0.0, 1.0, 2.0, 3.0])
    y = torch.zeros(3)
    copy = host(y)
    y += 1
    assert np.array_equal(copy, [0.0, 0.0, 0.0])


def test_distribution_checks_are_off_inside_and_restored_after_an_error():
    before = torch.distributions.Distribution._validate_args
    try:
        with distribution_checks_off():
            assert torch.distributions.Distribution._validate_args is False
            # Without the checks a bad scale passes construction silently.
            torch.distributions.Normal(torch.zeros(1), -torch.ones(1))
            raise RuntimeError("leave early")
    except RuntimeError:
        pass
    assert torch.distributions.Distribution._validate_args is before
