"""Hypothesis runs derandomized by default, so the suite (and CI) sees the same examples every
time and a failure reproduces, whatever else a run imports (``stable_draws``); explore fresh
examples with

    HYPOTHESIS_PROFILE=explore python -m pytest          # random seeds, the local example DB
"""

import os

import pytest
from hypothesis import settings
from stable_draws import code_constants_ignored

settings.register_profile("default", derandomize=True)
settings.register_profile("explore", derandomize=False)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "default"))


@pytest.fixture(autouse=True, scope="session")
def draws_independent_of_imports():
    """Derandomised examples without the literals Hypothesis collects from the imported modules."""
    if settings().derandomize:
        with code_constants_ignored():
            yield
    else:
        yield


@pytest.fixture
def one_torch_thread():
    """One torch thread for the test, as `fuzzynav train` and the experiment's workers run (two
    threads beside a busy process crawl); the count is put back after."""
    import torch

    previous = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(previous)


@pytest.fixture
def float64():
    """torch's default dtype float64 for the test (comparisons to 1e-12), put back after."""
    import torch

    previous = torch.get_default_dtype()
    torch.set_default_dtype(torch.float64)
    yield
    torch.set_default_dtype(previous)
