"""The recording's own process: the sim thread hands it plain values, it talks to rerun.

The sim thread only copies what it logs (a few small arrays per logged tick) and collects jobs,
a writer-side method and its arguments; every ``jobs_per_put`` jobs it pickles them and a
sender thread pipes the bytes to the writer process, which runs the jobs in the order they came,
builds the archetypes and sends them to rerun. Nothing of the recording shares the sim's
interpreter lock: rerun's archetype building, the JPEG encoding and rerun's own threads run in
the other process (a writer *thread* would hold the lock while the sim waits for it, and on a
loaded machine a descheduled writer holding it stalls the sim for a whole time slice).

The writer-side state lives in :class:`~sag_app.sim.record_stream.Sink` objects (a logger's
buffers and ``write_*`` methods): made on the sim side, registered with
:meth:`RecordWriter.sink`, moved to the writer process (:mod:`sag_app.sim.record_stream`) by
value, and referenced by the jobs after that. High-rate entities are buffered as
:class:`Rows` and sent as columns (``send_columns``, one chunk per ``rows_per_chunk`` rows).
Jobs never see ``MjData`` or anything the simulation may change later, so the recording
cannot feed back into the trajectory.

A writer made with a stream (:meth:`RecordWriter.inline`, tests) runs every job at once in the
caller's thread, where an error is raised at once; in the process, errors are logged there and
raised by :meth:`RecordWriter.close`.
"""

from __future__ import annotations

import functools
import logging
import multiprocessing as mp
import pickle
import queue
import signal
import threading
import time
from collections.abc import Callable, Sequence
from multiprocessing.connection import Connection
from typing import Any, TypeVar

import numpy as np
import rerun as rr

from sag_app.errors import SagError
from sag_app.sim.record_stream import Job, Jobs, Sink, StreamSpec, serve

__all__ = [
    "Block", "RecordWriter", "RecordingError", "Rows", "Sink", "StreamSpec", "TIMELINE",
    "sim_time_column",
]  # fmt: skip

log = logging.getLogger(__name__)

TIMELINE = "sim_time"
ROWS_PER_CHUNK = 1000  # rows of one entity per column chunk written to a file
JOBS_PER_PUT = 64  # jobs the sim thread collects before it hands them over
MAX_PUTS = 500  # job lists waiting at most (then the sim thread waits for the writer)
MAX_QUEUED_BYTES = 256 * 1024 * 1024  # and bytes waiting at most (a camera frame is ~2 MB)
_S = TypeVar("_S", bound="Sink")


def sim_time_column(t_s: Sequence[float]) -> rr.TimeColumn:
    """``sim_time`` of rows at ``t_s`` [s], rounded to the nanosecond as ``rr.set_time`` does
    (``rr.TimeColumn`` would truncate: 10.032 s would become 10.031999999 s)."""
    ns = np.round(np.asarray(t_s, dtype=np.float64) * 1e9).astype(np.int64)
    return rr.TimeColumn(TIMELINE, duration=ns.astype("timedelta64[ns]"))


class RecordingError(SagError):
    """Writing the recording failed (the first error is named)."""

    exit_code = 3


class Rows(Sink):
    """One entity's rows over ``sim_time``, sent as columns (one chunk per flush).

    Each row holds the ``varying`` components given to :meth:`add` (arrays with a leading
    instance axis, of the same length within a row, the length may change between rows) and
    the ``fixed`` ones given once (the same instances on every row: a splat colour, labels).
    A row is exactly what one ``rec.log(path, archetype(**varying, **fixed))`` would write.

    Args:
        path: the entity path.
        archetype: the rerun archetype class (``rr.Scalars``, ``rr.Points3D``, ...).
        fixed: component name -> its instances on every row (a sequence).
        rows_per_chunk: flush once this many rows are buffered.
    """

    def __init__(
        self, path: str, archetype: Any, fixed: dict[str, Sequence[Any]], rows_per_chunk: int
    ) -> None:
        self.path, self.archetype = path, archetype
        self.fixed = {name: list(value) for name, value in fixed.items()}
        self.rows_per_chunk = rows_per_chunk
        self._t: list[float] = []
        self._values: dict[str, list[np.ndarray]] = {}

    def add(self, t: float, **varying: np.ndarray) -> None:
        """Buffer one row at sim time ``t`` [s] (writer side)."""
        self._t.append(t)
        for name, value in varying.items():
            self._values.setdefault(name, []).append(np.atleast_1d(value))
        if len(self._t) >= self.rows_per_chunk:
            self.flush()

    def flush(self) -> None:
        """Send the buffered rows as one chunk."""
        n = len(self._t)
        if n == 0:
            return
        times = sim_time_column(self._t)
        lengths = [len(v) for v in next(iter(self._values.values()))]
        stacked = {name: np.concatenate(vs) for name, vs in self._values.items()}
        columns = list(self.archetype.columns(**stacked).partition(lengths))
        for name, value in self.fixed.items():
            each = self.archetype.columns(**{name: value * n}).partition([len(value)] * n)
            columns += list(each)
        self.rec.send_columns(self.path, indexes=[times], columns=columns)
        self._t, self._values = [], {}


class Block:
    """Fixed-shape rows collected on the sim side and handed over as arrays, ``n`` at a time.

    A logged tick costs a few slice copies into preallocated arrays instead of a job with its
    own small arrays to pickle; ``job(t, **columns)`` gets ``t`` (k,) [s] and each column
    (k, *shape) of the rows since the last hand-over.

    Args:
        writer: the writer the rows go to (it hands over what is left when it closes).
        job: the writer-side method that takes a block.
        n: rows per hand-over.
        shapes: column name -> shape of one row's value.
    """

    def __init__(
        self, writer: RecordWriter, job: Callable[..., object], n: int, **shapes: tuple[int, ...]
    ) -> None:
        self.writer, self.job, self.n = writer, job, n
        self._t = np.empty(n)
        self._columns = {name: np.empty((n, *shape)) for name, shape in shapes.items()}
        self._k = 0
        writer._blocks.append(self)

    def add(self, t: float, **values: Any) -> None:
        """One row at sim time ``t`` [s] (copied at once)."""
        k = self._k
        self._t[k] = t
        columns = self._columns
        for name, value in values.items():
            columns[name][k] = value
        self._k = k + 1
        if self._k == self.n:
            self.hand_over()

    def hand_over(self) -> None:
        """Submit the rows collected so far (copies)."""
        k, self._k = self._k, 0
        if k:
            columns = {name: a[:k].copy() for name, a in self._columns.items()}
            self.writer.submit(self.job, self._t[:k].copy(), **columns)


class RecordWriter:
    """Runs the recording's jobs in order: in a writer process, or inline on a given stream.

    Args:
        spec: where the writer process records (None: inline, on ``rec``).
        rec: the stream of an inline writer.
        rows_per_chunk: rows per column chunk of every :class:`Rows` made by :meth:`rows`.
        jobs_per_put: jobs handed over together (1 for a live viewer).
        max_puts: queue bound (job lists); a sim thread that gets this far ahead waits (and
            once :data:`MAX_QUEUED_BYTES` wait).
    """

    def __init__(
        self,
        spec: StreamSpec | None = None,
        rec: rr.RecordingStream | None = None,
        rows_per_chunk: int = ROWS_PER_CHUNK,
        jobs_per_put: int = JOBS_PER_PUT,
        max_puts: int = MAX_PUTS,
    ) -> None:
        if (spec is None) == (rec is None):
            raise ValueError("a RecordWriter records to a spec (a process) or to a stream")
        self.spec, self._rec = spec, rec
        self.rows_per_chunk = rows_per_chunk
        self.jobs_per_put = jobs_per_put
        self.incomplete: str | None = None  # why the file is not whole, once closed
        self._sinks: list[Sink] = []
        self._blocks: list[Block] = []
        self._new: list[tuple[int, type[Sink], bytes]] = []
        self._pending: list[Job] = []
        self._blobs: queue.Queue[bytes | None] = queue.Queue(max_puts)
        self._queued_bytes = 0
        self._room = threading.Condition()
        self._proc: mp.process.BaseProcess | None = None
        self._conn: Connection | None = None
        self._sender: threading.Thread | None = None
        self._send_error: BaseException | None = None

    @classmethod
    def inline(cls, rec: rr.RecordingStream, rows_per_chunk: int = ROWS_PER_CHUNK) -> RecordWriter:
        """A writer that runs each job at once on ``rec`` in the caller's thread."""
        return cls(rec=rec, rows_per_chunk=rows_per_chunk)

    def sink(self, sink: _S) -> _S:
        """Register ``sink``: its state goes to the writer with the next jobs handed over."""
        sink._sink_key = len(self._sinks)
        self._sinks.append(sink)
        if self._rec is not None:
            sink.rec = self._rec
        else:
            self._new.append((sink._sink_key, type(sink), pickle.dumps(vars(sink), -1)))
        return sink

    def rows(self, path: str, archetype: Any, **fixed: Sequence[Any]) -> Rows:
        """A registered :class:`Rows` buffer (sent when full and when the writer closes)."""
        return self.sink(Rows(path, archetype, fixed, self.rows_per_chunk))

    def start(self) -> None:
        """Start the writer process (jobs submitted until then are kept for it)."""
        if self.spec is None or self._proc is not None:
            return
        ctx = mp.get_context("spawn")  # never fork a process that holds threads and GL
        self._conn, child = ctx.Pipe()
        self._proc = ctx.Process(target=serve, args=(child, self.spec), name="sag-recorder",
                                 daemon=True)  # fmt: skip
        self._proc.start()
        child.close()
        self._sender = threading.Thread(target=self._send, name="sag-recorder-pipe", daemon=True)
        self._sender.start()
        self._hand_over()

    def block(self, job: Callable[..., object], **shapes: tuple[int, ...]) -> Block:
        """A :class:`Block` of rows for ``job``, handed over every ``jobs_per_put`` rows."""
        return Block(self, job, self.jobs_per_put, **shapes)

    def submit(self, job: Callable[..., object], *args: Any, **kwargs: Any) -> None:
        """Hand ``job(*args, **kwargs)`` to the writer (sim thread: the arguments must be
        copies)."""
        if kwargs:
            job = functools.partial(job, **kwargs)
        if self._rec is not None:
            job(*args)  # errors surface at once here
            return
        self._pending.append((job, args))
        if len(self._pending) >= self.jobs_per_put and self._proc is not None:
            self._hand_over()

    def close(self, timeout_s: float) -> None:
        """Run what is queued, flush the buffers and stop the writer, waiting ``timeout_s``
        at most; :attr:`incomplete` then says whether the file is whole.

        Raises:
            RecordingError: a job failed (after everything else was written), or the writer
                process died.
        """
        for block in self._blocks:
            block.hand_over()
        if self._rec is not None:
            failures = Jobs()
            for sink in self._sinks:
                failures.run((sink.flush, ()))
            self._raise(failures.n_failed, failures.first)
            return
        proc, self._proc = self._proc, None
        if proc is None:
            return
        start = time.perf_counter()
        report = self._finish(timeout_s)
        if report is None:
            if proc.is_alive():
                log.error("the recorder process did not finish within %.0f s: the recording is "
                          "closed without what it still had", timeout_s)  # fmt: skip
                proc.kill()
            proc.join(timeout=5.0)
            if proc.exitcode not in (0, -signal.SIGKILL):
                raise RecordingError(f"the recorder process died (exit code {proc.exitcode})")
            return
        proc.join(timeout=5.0)
        n_failed, first, self.incomplete = report
        log.debug("recorder closed in %.2f s", time.perf_counter() - start)
        self._raise(n_failed, first)

    def _finish(self, timeout_s: float) -> tuple[int, str | None, str | None] | None:
        """Hand over the rest and the close; the writer's report, or None in ``timeout_s``."""
        assert self._conn is not None and self._sender is not None
        deadline = time.perf_counter() + timeout_s
        try:
            self._hand_over(timeout_s)
            self._put(pickle.dumps(("close", None)), max(0.0, deadline - time.perf_counter()))
            self._blobs.put(None, timeout=max(0.0, deadline - time.perf_counter()))
        except queue.Full:
            return None
        self._sender.join(max(0.0, deadline - time.perf_counter()))
        try:
            if self._conn.poll(max(0.0, deadline - time.perf_counter())):
                report: tuple[int, str | None, str | None] = self._conn.recv()
                return report
        except (EOFError, OSError):
            pass
        finally:
            self._conn.close()
        return None

    def _hand_over(self, timeout_s: float | None = None) -> None:
        """Pickle the new sinks and the pending jobs (sim thread) for the sender.

        Raises:
            queue.Full: no room within ``timeout_s`` (None: waits for room).
        """
        if self._new:
            self._put(pickle.dumps(("sinks", self._new), -1), timeout_s)
            self._new = []
        if self._pending:
            self._put(pickle.dumps(("jobs", self._pending), -1), timeout_s)
            self._pending = []

    def _put(self, blob: bytes, timeout_s: float | None) -> None:
        with self._room:
            if not self._room.wait_for(lambda: self._queued_bytes < MAX_QUEUED_BYTES, timeout_s):
                raise queue.Full
            self._queued_bytes += len(blob)
        self._blobs.put(blob, timeout=timeout_s)

    def _send(self) -> None:
        """The sender thread: pipe the blobs to the writer (dropping them once it is gone)."""
        assert self._conn is not None
        while (blob := self._blobs.get()) is not None:
            with self._room:
                self._queued_bytes -= len(blob)
                self._room.notify()
            if self._send_error is None:
                try:
                    self._conn.send_bytes(blob)
                except OSError as exc:  # the writer died: the sim goes on without it
                    self._send_error = exc
                    log.error("the recorder process is gone (%s): the run goes on unrecorded",
                              exc)  # fmt: skip

    @staticmethod
    def _raise(n_failed: int, first: str | None) -> None:
        if n_failed:
            raise RecordingError(f"{n_failed} recording job(s) failed, the first: {first}")
