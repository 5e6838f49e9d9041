import pytest

import impact
from impact.params import Drive


@pytest.fixture(scope="session")
def prescribed():
    """Reference unit with the prescribed horn drive (no transducer)."""
    return impact.Params(drive=Drive(source="prescribed"))
