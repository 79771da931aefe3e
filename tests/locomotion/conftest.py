import pytest

from joistbt.locomotion import load_robot


@pytest.fixture(scope="session")
def robot():
    return load_robot()
