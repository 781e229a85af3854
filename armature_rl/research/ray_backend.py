"""The sweep's Ray backend: a Ray task per run on a cluster (``sweep --ray ADDRESS``).

``ray`` is an optional extra, imported only here and only for ``--ray``.  Ray itself retries a
wrong address for minutes with warnings only, so the connection is given `CONNECT_SECONDS`
and then refused with the address named.
"""

from __future__ import annotations

import threading
from typing import Callable

from ..common.errors import ArmatureRLError, one_line
from ..common.presets import SHIPPED_PRESETS

# How long `ray.init` may take to join a cluster before the sweep gives up (the whole command then fails
# within 15 s); ``local``, a cluster started here, is waited for (`connect`).
CONNECT_SECONDS = 12.0
# What a Ray job's upload of the checkout leaves out: environments, outputs, history.
RAY_EXCLUDES = [".venv*", ".git", "out", "results", "build", "bench/_results", "bench/_tmp", "**/__pycache__"]


def connect(ray, address: str | None, seconds: float = CONNECT_SECONDS) -> None:
    """`ray.init` on ``address``, refused with the address named when it fails or has not joined the
    cluster within ``seconds`` (it runs in a daemon thread, left behind then: the sweep ends).  The
    job's upload of the checkout is part of joining: a cluster that takes longer to take it is joined
    by calling ``ray.init`` first (`RayBackend` then uses that connection)."""
    failure: list = []

    def init() -> None:
        try:
            # The checkout (the engine and its presets, beside it) goes to the cluster with the job, so
            # workers elsewhere run this same code; a caller that started Ray itself gives its own
            # runtime_env, or runs where the checkout is.
            ray.init(address=address, log_to_driver=False, include_dashboard=False,
                     runtime_env={"working_dir": str(SHIPPED_PRESETS.parent), "excludes": RAY_EXCLUDES})
        except Exception as error:  # noqa: BLE001 - whatever Ray raises, the user's fix is the address
            failure.append(error)

    if address in (None, "local"):
        # A cluster started here, waited for (5 s, more under load), and from this thread: Ray ties the
        # processes it starts to the thread that started them (a thread's local cluster died with it).
        init()
        joining = None
    else:
        joining = threading.Thread(target=init, name="ray-init", daemon=True)
        joining.start()
        joining.join(seconds)
    shown = address or "(none: a cluster started on this machine)"
    fix = "start one with `ray start --head` and give the address it prints, or leave --ray out to run locally"
    if joining is not None and joining.is_alive():
        raise ArmatureRLError(f"--ray {shown}: no Ray cluster answered within {seconds:g} s: {fix}")
    if failure:
        raise ArmatureRLError(f"--ray {shown}: cannot join a Ray cluster there "
                              f"({one_line(str(failure[0]))[:200]}): {fix}")


class RayBackend:
    """A Ray task per run of ``run`` on the cluster at ``address`` (Ray's own retries off: the sweep's
    scheduler retries).

    A run's ``peak_memory_mib`` here is a Ray worker's: a process Ray started, holding Ray's own
    modules and connections besides the engine (measured: 92 MiB resident when a run began, against
    51 MiB in a local worker, a fork of the sweep's process), so it is not comparable with the local
    workers'; ``peak_memory_mib - start_memory_mib``, what the run added, is (12 MiB for a thesis
    vline or a tuned quarter circle on both)."""

    def __init__(self, address: str | None, run: Callable):
        try:
            import ray
        except ImportError:
            raise ArmatureRLError("--ray needs ray, an optional extra: pip install 'ray>=2.50'") from None
        self.ray = ray
        if not ray.is_initialized():
            connect(ray, address)
        self._remote = ray.remote(run).options(num_cpus=1, max_retries=0)
        self.capacity = max(int(ray.cluster_resources().get("CPU", 1)) * 2, 1)
        self._running: dict = {}

    def submit(self, spec: object, handle: object) -> None:
        self._running[self._remote.remote(spec)] = handle

    def wait(self) -> list[tuple[object, dict | None, str]]:
        done, _ = self.ray.wait(list(self._running), num_returns=1)
        ended = []
        for ref in done:
            handle = self._running.pop(ref)
            try:
                ended.append((handle, self.ray.get(ref), ""))
            except self.ray.exceptions.RayError as error:  # the worker or its node died
                ended.append((handle, None, one_line(f"{type(error).__name__}: {error}")[:300]))
        return ended

    def close(self) -> None:
        for ref in self._running:
            self.ray.cancel(ref, force=True)
