"""Running a sweep's points on a Dask cluster: the scheduler given as an address
'scheme://host:port', a dask.distributed Client or a cluster object; a point that kills its
workers (the scheduler's allowed-failures: KilledWorker) is recorded as an error. An address must
answer within SCHEDULER_TIMEOUT seconds. Dask workers must be able to import rodbreak and the
task's module.

dask.distributed is an optional dependency (the ``distributed`` extra): it is imported only when
a scheduler is asked for, and without it that request is refused with DistributedMissingError,
one line naming the extra, before any point runs.
"""

from __future__ import annotations

import contextlib
import socket
import sys
import uuid
from collections.abc import Iterator
from typing import Any

from ...errors import ParameterError
from .local import OnRecord
from .tasks import crash_record, execute

#: seconds to wait for a Dask scheduler to answer before giving up
SCHEDULER_TIMEOUT = 10.0
DASK_SCHEMES = ("tcp", "tls", "ws", "wss", "ucx", "inproc")


#: how to install what a Dask scheduler needs
DISTRIBUTED_INSTALL = 'pip install "rodbreak[distributed]"'


class SchedulerError(ParameterError):
    """The Dask scheduler address is malformed or no scheduler answers there."""


class DistributedMissingError(SchedulerError):
    """A Dask scheduler was asked for, but dask.distributed (the ``distributed`` extra) is not installed."""


def require_distributed():
    """The dask.distributed module, imported now; DistributedMissingError (one line naming the
    ``distributed`` extra) if it cannot be imported."""
    try:
        import distributed
    except ImportError as exc:
        missing = getattr(exc, "name", None) or "distributed"
        raise DistributedMissingError(
            f"a Dask scheduler needs dask.distributed ({missing!r} cannot be imported): "
            f"{DISTRIBUTED_INSTALL}, or leave out the scheduler to run on local processes") from None
    return distributed


def _client_class() -> type | None:
    """dask.distributed's Client if that module is already imported (a Client object exists only
    then), else None; imports nothing."""
    module = sys.modules.get("distributed")
    return getattr(module, "Client", None)


def _split_address(address: str) -> tuple[str, str, int | None]:
    """(scheme, host, port) of a scheduler address 'scheme://host:port' (scheme tcp if left out)."""
    scheme, sep, location = address.partition("://")
    if not sep:
        scheme, location = "tcp", address
    if scheme in ("inproc", "ucx"):
        return scheme, location, None
    host, colon, port = location.rpartition(":")
    host = host[1:-1] if host.startswith("[") and host.endswith("]") else host  # [IPv6]
    if not colon or not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise ValueError("host:port")
    return scheme, host, int(port)


def check_scheduler(scheduler: Any) -> Any:
    """The scheduler as run_sweep takes it (an address string is stripped and its form checked),
    or SchedulerError for an address that is not 'scheme://host:port' with a Dask scheme, and
    DistributedMissingError for any scheduler when dask.distributed is not installed."""
    if scheduler is None:
        return None
    if not isinstance(scheduler, str):
        client_class = _client_class()
        is_client = client_class is not None and isinstance(scheduler, client_class)
        if is_client or hasattr(scheduler, "scheduler_address"):
            require_distributed()
            return scheduler
        raise SchedulerError(f"scheduler must be an address like 'tcp://host:8786', a dask.distributed "
                             f"Client or a cluster object, got {scheduler!r}")
    address = scheduler.strip()
    scheme = address.partition("://")[0] if "://" in address else "tcp"
    try:
        if scheme not in DASK_SCHEMES:
            raise ValueError("scheme")
        _split_address(address)
    except ValueError:
        raise SchedulerError(f"scheduler must be a Dask address like 'tcp://host:8786' (schemes: "
                             f"{', '.join(DASK_SCHEMES)}), got {scheduler!r}") from None
    require_distributed()
    return address


def probe_scheduler(address: str, timeout: float) -> None:
    """SchedulerError at once if nothing listens at a tcp address (refused, unknown host) or after timeout."""
    scheme, host, port = _split_address(address)
    if scheme != "tcp":
        return
    try:
        socket.create_connection((host, port), timeout=timeout).close()
    except OSError as exc:
        reason = f"no answer within {timeout:g} s" if isinstance(exc, TimeoutError) else (exc.strerror or str(exc))
        raise SchedulerError(f"cannot reach the Dask scheduler at {address}: {reason}; check the address "
                             "and that the scheduler is running") from None


def _abandon_client(exc: BaseException) -> None:
    """Mark the Client whose constructor raised exc as closed, so that its __del__ does not wait
    (twice the timeout) and print a traceback at exit."""
    Client = require_distributed().Client
    tb = exc.__traceback__
    while tb is not None:
        client = tb.tb_frame.f_locals.get("self")
        if isinstance(client, Client):
            with contextlib.suppress(Exception):
                client._loop_runner.stop()
            with contextlib.suppress(Exception):
                client.status = "closed"
            return
        tb = tb.tb_next


@contextlib.contextmanager
def _dask_client(scheduler: Any) -> Iterator[Any]:
    """A dask.distributed Client for an address, a cluster object or a Client (used as is)."""
    Client = require_distributed().Client
    scheduler = check_scheduler(scheduler)
    if isinstance(scheduler, Client):
        yield scheduler
        return
    address = scheduler if isinstance(scheduler, str) else scheduler.scheduler_address
    try:
        client = Client(scheduler, set_as_default=False, timeout=SCHEDULER_TIMEOUT)
    except (OSError, ValueError, TypeError) as exc:  # TimeoutError is an OSError
        _abandon_client(exc)
        raise SchedulerError(f"cannot connect to the Dask scheduler at {address}: "
                             f"{str(exc).splitlines()[0] if str(exc) else type(exc).__name__}") from None
    with client:
        yield client


def run_dask(todo: list[tuple[str, dict]], path: str, scheduler: Any, retries: int, on_record: OnRecord) -> None:
    """Run the points on a Dask cluster (client.map + as_completed); a point that kills workers is an error."""
    distributed = require_distributed()
    KilledWorker, as_completed = distributed.KilledWorker, distributed.as_completed
    run_id = uuid.uuid4().hex[:8]
    with _dask_client(scheduler) as client:
        keys = [f"rodbreak-sweep-{key}-{run_id}" for key, _ in todo]
        futures = client.map(execute, [params for _, params in todo], [path] * len(todo),
                             [retries] * len(todo), key=keys, pure=False)
        points = dict(zip(keys, todo))
        try:
            for future in as_completed(futures, loop=client.loop):
                key, params = points[future.key]
                try:
                    record = future.result()
                except KilledWorker as exc:
                    record = crash_record(f"KilledWorker: {exc}", 1)
                on_record(key, params, record)
        except BaseException:
            client.cancel(futures)
            raise
