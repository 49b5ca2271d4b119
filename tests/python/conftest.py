import numpy as np
import pytest

import rotorgym  # noqa: F401  (registers the environments)

HOVER_ACTION = None


@pytest.fixture
def hover_action():
    """The normalized action whose thrusts equal m g / 4 on every rotor."""
    f_hover = 0.482 * 9.81 / 4.0
    return np.full(4, 2.0 * f_hover / 2.5 - 1.0, dtype=np.float32)
