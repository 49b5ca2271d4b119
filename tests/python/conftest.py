import numpy as np
import pytest

import rotorgym  # noqa: F401  (registers the environments)

HOVER_ACTION = None


@pytest.fixture
def hover_action():
    """The normalized action whose thrusts equal m g / 4 on every rotor."""
    f_hover = 0.482 * 9.81 / 4.0
    return np.full(4, 2.0 * f_hover / 2.5 - 1.0, dtype=np.float32)

# Stable-Baselines3 and PyTorch live only in the trainers' venv: `make train-test` names
# test_sb3.py on its command line (which bypasses this list), so it runs there, where a
# missing SB3 fails it; the main venv's `pytest` leaves it out instead of skipping it.
collect_ignore = ["test_sb3.py"]
