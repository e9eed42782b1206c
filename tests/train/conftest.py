import pytest
import torch


@pytest.fixture(scope="module")
def one_torch_thread():
    """What the trainer does (``ppo.torch_threads = 1``); on 2 shared cores it is much faster."""
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)
