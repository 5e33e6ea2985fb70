"""One Ray instance for the tests of this folder that need Ray processes, limited to two CPUs
(this machine's) and without the dashboard; scripts run as subprocesses join it through
RAY_ADDRESS, as they would join a cluster. Ray is imported only when a test asks for it, so
without the rllib extra these tests are skipped (each module's importorskip) and nothing
here fails."""

import pytest


@pytest.fixture(scope="session")
def ray_address():
    ray = pytest.importorskip("ray")
    ctx = ray.init(address="local", num_cpus=2, include_dashboard=False)
    try:
        yield ctx.address_info["gcs_address"]
    finally:
        ray.shutdown()
