"""One Ray instance for the tests of this folder that need Ray processes, limited to two CPUs
(this machine's) and without the dashboard; scripts run as subprocesses join it through
RAY_ADDRESS, as they would join a cluster (so Ray starts once). Ray is imported only when a
test asks for it: without the rllib extra these tests are skipped (each module's
importorskip) and nothing here fails."""

import pytest


@pytest.fixture(scope="session")
def ray_address():
    ray = pytest.importorskip("ray")
    from searoom.rllib import init_ray

    # The scripts' own way to start a local instance.
    info = init_ray(None, num_cpus=2)
    try:
        assert ray.cluster_resources()["CPU"] == 2
        yield info["gcs_address"]
    finally:
        ray.shutdown()
