"""Past one machine: ``make reproduce`` runs and tuning workers as Ray tasks (the ``[cluster]`` extra).

Each (experiment, seed) run is one task asking for its CPUs (and a GPU where ``--device`` asks for
one). It trains and tests in a scratch folder on whichever node runs it and returns the finished
folder as a tar archive; the driver unpacks it beside the target and renames it into place, so a
run folder under ``--runs-dir`` is complete or absent, whether or not the nodes share a filesystem.
A task whose node dies is retried by Ray (``max_retries``); the retry trains the same seed again, so
the table equals an uninterrupted run's. Tuning workers are tasks too, against a shared storage.
"""

from __future__ import annotations

import io
import os
import shutil
import tarfile
import tempfile
from collections.abc import Callable
from pathlib import Path
from types import ModuleType
from typing import Any, Protocol, Self, TypeVar

from harness.core.errors import HarnessError
from harness.execution.pool import Event
from harness.runfolder.status import check_run_dir, prepare_run_dir

RETRIES = 3  # a task is run again this many times when its worker or node dies
SCRATCH_ENV = "HARNESS_RAY_SCRATCH"  # where tasks train (default: the node's temp folder)
NODE_ENV = "HARNESS_RAY_NODE"  # set in tuning workers: the node, recorded in each trial's user_attrs


class RunJob(Protocol):
    """What the backend needs of a run (the reproduce matrix's ``Job``): its key (``EXPERIMENT/seed-N``),
    its run folder and device, and a copy of it that trains elsewhere."""

    @property
    def key(self) -> str: ...

    @property
    def run_dir(self) -> Path: ...

    @property
    def device(self) -> str: ...

    def moved(self, run_dir: Path) -> Self: ...


JobT = TypeVar("JobT", bound=RunJob)
SettingsT = TypeVar("SettingsT")


def require_ray() -> ModuleType:
    """The ray module, or one clear line saying what to install."""
    try:
        import ray
    except ImportError:
        raise HarnessError("--ray needs Ray: pip install -e '.[cluster]' (Ray 2.61)") from None
    return ray


def connect(address: str) -> ModuleType:
    """Connect this process to the cluster at ``address`` (auto, HOST:PORT or ray://HOST:PORT)."""
    ray = require_ray()
    if not ray.is_initialized():
        try:
            ray.init(address=address, log_to_driver=False, logging_level="ERROR")
        except (ConnectionError, ValueError, RuntimeError) as error:
            reason = str(error).strip().splitlines()[0] if str(error).strip() else type(error).__name__
            raise HarnessError(f"cannot reach the Ray cluster at {address}: {reason}") from None
    return ray


def alive_nodes(ray: ModuleType) -> int:
    return sum(1 for node in ray.nodes() if node.get("Alive"))


def _archive(folder: Path) -> bytes:
    buffer = io.BytesIO()
    with tarfile.open(fileobj=buffer, mode="w:gz") as tar:
        tar.add(folder, arcname=".")
    return buffer.getvalue()


def train_remotely(run_job: Callable[[JobT], None], job: JobT, threads: int) -> bytes:
    """In a Ray task: ``run_job`` (train and test) ``job`` in a scratch folder; return the finished
    folder, archived."""
    import ray
    import torch

    torch.set_num_threads(threads)
    node = ray.get_runtime_context().get_node_id()
    root = os.environ.get(SCRATCH_ENV) or None
    scratch = Path(tempfile.mkdtemp(prefix=f"harness-{node[:12]}-", dir=root))
    try:
        run_dir = scratch / job.key
        run_job(job.moved(run_dir))
        return _archive(run_dir)
    finally:
        shutil.rmtree(scratch, ignore_errors=True)


def install_run(archive: bytes, run_dir: Path) -> None:
    """Unpack a finished run next to ``run_dir`` and rename it into place: never half a folder.

    A new folder is renamed in whole. Into an existing one (a killed or failed run of ours, checked
    by :func:`check_run_dir` before the task was sent), the run's files replace only the harness's
    own, as a local restart does, and ``status`` comes last, so the folder never says done early.
    """
    run_dir.parent.mkdir(parents=True, exist_ok=True)
    incoming = Path(tempfile.mkdtemp(prefix=f".{run_dir.name}.incoming-", dir=run_dir.parent))
    with tarfile.open(fileobj=io.BytesIO(archive), mode="r:gz") as tar:
        tar.extractall(incoming, filter="data")
    if not run_dir.exists():
        os.replace(incoming, run_dir)
        return
    prepare_run_dir(run_dir)  # the harness's files go, anything else in the folder stays
    for entry in sorted(incoming.iterdir(), key=lambda path: path.name == "status"):
        os.replace(entry, run_dir / entry.name)
    incoming.rmdir()


def _wait_all(
    ray: ModuleType,
    refs: dict[Any, str],
    on_done: Callable[[str, Any], None],
    on_error: Callable[[str, str], None],
    tick: Callable[[], None],
) -> None:
    """Wait for every task, one completion at a time; Ctrl-C cancels those still pending."""
    pending = list(refs)
    try:
        while pending:
            done, pending = ray.wait(pending, num_returns=1, timeout=1.0)
            tick()
            for ref in done:
                try:
                    on_done(refs[ref], ray.get(ref))
                except ray.exceptions.RayError as error:
                    text = str(error).strip().splitlines()
                    on_error(refs[ref], text[-1] if text else type(error).__name__)
    except KeyboardInterrupt:
        for ref in pending:
            ray.cancel(ref, force=True)
        raise


def run_jobs_on_ray(
    run_job: Callable[[JobT], None],
    jobs: list[JobT],
    address: str,
    on_event: Callable[[Event], None],
    tick: Callable[[], None],
    threads: int,
) -> None:
    """Every job as a Ray task running ``run_job`` (longest first, as ordered), each folder installed
    as it arrives."""
    ray = connect(address)
    sendable = []
    for job in jobs:  # the local rules for a run folder: a file, someone's files, a live run refused
        try:
            check_run_dir(job.run_dir)
            sendable.append(job)
        except HarnessError as error:
            on_event(Event("failed", job.key, str(error)))
    gpus = 1 if any(job.device.startswith("cuda") for job in jobs) else 0
    remote = ray.remote(num_cpus=threads, num_gpus=gpus, max_retries=RETRIES)(train_remotely)
    refs = {remote.remote(run_job, job, threads): job.key for job in sendable}
    by_key = {job.key: job for job in jobs}

    def done(key: str, archive: Any) -> None:
        try:
            install_run(archive, by_key[key].run_dir)
        except HarnessError as error:  # its folder changed hands while the task ran
            on_event(Event("failed", key, str(error)))
            return
        on_event(Event("done", key))

    _wait_all(ray, refs, done, lambda key, reason: on_event(Event("failed", key, reason)), tick)


def tune_remotely(worker: Callable[[SettingsT, int], None], settings: SettingsT, index: int) -> None:
    """In a Ray task: one Optuna ``worker`` on the shared storage, one torch thread."""
    import ray
    import torch

    torch.set_num_threads(1)
    os.environ[NODE_ENV] = ray.get_runtime_context().get_node_id()
    os.chdir(
        tempfile.mkdtemp(prefix="harness-tune-", dir=os.environ.get(SCRATCH_ENV) or None)
    )  # trial folders
    worker(settings, index)


def check_cluster_storage(address: str, journal: bool) -> None:
    """Connect; refuse a journal file (``journal``) when the cluster has more than one node."""
    ray = connect(address)
    if journal and (nodes := alive_nodes(ray)) > 1:
        raise HarnessError(
            f"a journal file is only safe on one machine and this Ray cluster has {nodes} nodes; "
            "use --storage postgresql://..."
        )


def tune_on_ray(
    worker: Callable[[SettingsT, int], None],
    settings: SettingsT,
    jobs: int,
    address: str,
    tick: Callable[[], None],
) -> list[str]:
    """``jobs`` Optuna workers, each ``worker(settings, index)``, as Ray tasks on the shared storage."""
    ray = connect(address)
    remote = ray.remote(num_cpus=1, max_retries=RETRIES)(tune_remotely)
    refs = {remote.remote(worker, settings, index): f"worker-{index}" for index in range(jobs)}
    failures: list[str] = []
    _wait_all(ray, refs, lambda key, _: None, lambda key, reason: failures.append(f"{key}: {reason}"), tick)
    return failures
