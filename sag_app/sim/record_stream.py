"""The writer process's side of the recording: its stream, its sinks and its job loop.

:class:`Sink` objects are made on the sim side and registered with
:class:`~sag_app.sim.record_writer.RecordWriter`; the writer process rebuilds them from their
state (:func:`serve`), and every job that names one runs on that copy.
"""

from __future__ import annotations

import logging
import os
import pickle
import signal
import traceback
from collections.abc import Callable
from dataclasses import dataclass
from multiprocessing.connection import Connection
from pathlib import Path
from typing import Any

import rerun as rr
import rerun.blueprint as rrb

log = logging.getLogger(__name__)

VIEWER_FLUSH_TIMEOUT_S = 5.0  # how long the end of a run waits for a live viewer [s]
FILE_FLUSH_TIMEOUT_S = 10.0  # how long the end of a run waits for the file's last bytes [s]
FILE_BATCHING = rr.ChunkBatcherConfig(flush_tick=30.0, flush_num_bytes=4 * 1024 * 1024)
Job = tuple[Callable[..., object], tuple[Any, ...]]
WRITER_NICE = 10  # the writer process's niceness above the run's (a lower CPU priority)


#: the sinks of the writer process, by key (empty elsewhere)
_SINKS: dict[int, Sink] = {}


def _sink_at(key: int) -> Sink:
    return _SINKS[key]


class Sink:
    """A logger's writer side: plain state and the methods that talk to rerun (``rec``).

    Once registered (:meth:`RecordWriter.sink`), a sink pickles as a reference to its copy in
    the writer process, so a job ``(sink.write_x, args)`` runs on that copy.
    """

    rec: rr.RecordingStream
    _sink_key: int = -1

    def __reduce__(self) -> tuple[Callable[[int], Sink], tuple[int]]:
        if self._sink_key < 0:
            raise pickle.PicklingError(f"{type(self).__name__} was never registered")
        return _sink_at, (self._sink_key,)

    def flush(self) -> None:
        """Send what is buffered (when the writer closes)."""


@dataclass(frozen=True)
class StreamSpec:
    """Where a recording goes: opened, and closed, in the writer process.

    Attributes:
        path: the ``.rrd`` file; recording_id: the stream's id; blueprint: makes the default
        layout (None: none); spawn: also stream to a spawned rerun viewer.
    """

    path: Path
    recording_id: str
    blueprint: Callable[[], rrb.Blueprint] | None = None
    spawn: bool = False

    def open(self) -> rr.RecordingStream:
        """The stream, saving to :attr:`path` (and to a spawned viewer)."""
        # a file wants few large chunks (each chunk carries ~1 KiB of metadata); a live viewer
        # wants them often
        batching = rr.ChunkBatcherConfig.LOW_LATENCY() if self.spawn else FILE_BATCHING
        rec = rr.RecordingStream("sag", recording_id=self.recording_id, batcher_config=batching)
        blueprint = None if self.blueprint is None else self.blueprint()
        self.path.parent.mkdir(parents=True, exist_ok=True)
        if self.spawn:
            rec.spawn(connect=False)  # launches the viewer process only
            rec.set_sinks(rr.FileSink(str(self.path)), rr.GrpcSink(), default_blueprint=blueprint)
        else:
            rec.save(str(self.path), default_blueprint=blueprint)
        return rec

    def close(self, rec: rr.RecordingStream) -> str | None:
        """Flush and disconnect (closing writes the footer ``rerun rrd verify`` checks).

        Returns:
            Why the file is incomplete (a full disk, a file-size limit), else None. Then the
            stream cannot be disconnected (that would wait for its dead file writer for ever):
            the writer process ends without it.
        """
        if not self.spawn:
            try:  # a full disk (or a file-size limit) stops rerun's file writer: its flush
                # then never completes, hence the bound
                rec.flush(timeout_sec=FILE_FLUSH_TIMEOUT_S)
            except RuntimeError as exc:
                return f"the recording {self.path.name} is incomplete ({exc})"
            rec.disconnect()
            return None
        try:  # a closed or crashed live viewer must not hold or fail the run
            rec.flush(timeout_sec=VIEWER_FLUSH_TIMEOUT_S)
        except RuntimeError as exc:
            log.warning("the rerun viewer did not take the whole stream (%s); see %s", exc,
                        self.path)  # fmt: skip
        rec.disconnect()
        return None


class Jobs:
    """Runs jobs, keeping the first error and counting the failures."""

    def __init__(self) -> None:
        self.n_failed = 0
        self.first: str | None = None

    def run(self, job: Job) -> None:
        fn, args = job
        try:
            fn(*args)
        except Exception as exc:  # noqa: BLE001 - kept, raised at close; the run goes on
            self.n_failed += 1
            if self.first is None:
                self.first = repr(exc)
                log.error("recording job %s failed:\n%s", getattr(fn, "__qualname__", fn),
                          traceback.format_exc())  # fmt: skip


def _register(rec: rr.RecordingStream, entries: list[tuple[int, type[Sink], bytes]]) -> None:
    """Make the sinks of one message (all first: their states may refer to each other)."""
    for key, cls, _ in entries:
        _SINKS[key] = cls.__new__(cls)
    for key, _, state in entries:
        sink = _SINKS[key]
        sink.__dict__.update(pickle.loads(state))
        sink.rec = rec


def serve(conn: Connection, spec: StreamSpec) -> None:
    """The writer process: open the stream, run the jobs until told to close, flush, report.

    Ctrl-C and SIGTERM reach it too; it ignores both (the sim closes it in order). A parent
    that dies closes the pipe, which ends it. It runs at a lower CPU priority than the run
    (:data:`WRITER_NICE`): on busy cores the recording waits, not the simulation (the queue's
    bound, :data:`~sag_app.sim.record_writer.MAX_PUTS`, holds the sim if it gets that far
    ahead)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    os.nice(WRITER_NICE)  # the sim and the vision worker first: the recording takes what is left
    jobs = Jobs()
    rec = spec.open()
    try:
        while (msg := pickle.loads(conn.recv_bytes()))[0] != "close":
            kind, payload = msg
            if kind == "sinks":
                jobs.run((_register, (rec, payload)))
            else:
                for job in payload:
                    jobs.run(job)
    except EOFError:
        return
    for sink in list(_SINKS.values()):
        jobs.run((sink.flush, ()))
    incomplete = spec.close(rec)
    conn.send((jobs.n_failed, jobs.first, incomplete))
    if incomplete is not None:
        os._exit(0)  # the stream's dead file writer would hold the interpreter's exit for ever
