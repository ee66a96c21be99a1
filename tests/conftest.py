"""Fixtures of every suite: the render backends. A test that takes ``backend`` runs once on
the CPU and once on the Vulkan device (lavapipe, from mesa-vulkan-drivers, in CI); without a
Vulkan device its Vulkan run fails and says what is missing, it never skips."""

from __future__ import annotations

import fastlerp_kernel as fk
import pytest
from fastlerp_kernel import vulkan


@pytest.fixture(scope="session")
def vk_backend() -> str:
    """'vulkan:N' of the device the tests use; fails the test when there is none."""
    try:
        chosen = fk.select_backend("vulkan")
    except vulkan.VulkanUnavailableError as exc:
        pytest.fail(
            f"the Vulkan tests need a Vulkan device (make test installs mesa-vulkan-drivers "
            f"for lavapipe): {exc}",
            pytrace=False,
        )
    # lavapipe compiles the path tracer at its first dispatch (27-34 s measured on the
    # loaded 2-core VM): once here, so that no test's 30 s dispatch watchdog counts it.
    from fastlerp_kernel.procedural import closed_furnace

    fk.render(closed_furnace({"type": "diffuse"}), samples=1, max_bounces=1, backend=chosen,
              timeout_s=600.0)  # fmt: skip
    return chosen


@pytest.fixture(scope="session", params=["cpu", "vulkan"])
def backend(request) -> str:
    """'cpu', then the vk_backend device: the render backends a backend-independent test
    must hold on."""
    if request.param == "cpu":
        return "cpu"
    return request.getfixturevalue("vk_backend")
