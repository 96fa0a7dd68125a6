import pytest

from zoco import scene, stance


@pytest.fixture(scope="session")
def flat():
    """The flat scene compiled with default options, and its settled stance."""
    compiled = scene.build(scene.flat_scene())
    return compiled, stance.settle(compiled)
