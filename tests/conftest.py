"""Hypothesis runs derandomized by default, so the suite (and CI) sees the same examples every
time and a failure reproduces; explore fresh examples with

    HYPOTHESIS_PROFILE=explore python -m pytest          # random seeds, the local example DB
"""

import os

from hypothesis import settings

settings.register_profile("default", derandomize=True)
settings.register_profile("explore", derandomize=False)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "default"))
