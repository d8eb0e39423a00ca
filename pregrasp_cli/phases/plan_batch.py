"""Run trials in worker processes with a per-trial timeout (the batch engine of ``plan`` and ``bench``).

:func:`run_batch` knows nothing about planning: it gets picklable top-level functions

- ``init_fn(*init_args) -> state``, run once per worker process (open the store, load the classifier);
- ``run_fn(state, job, report) -> plan``, one trial; ``report(partial_plan)`` hands over the plan as
  far as it got, so that a trial killed by its timeout is still recorded with its finished phases;
- ``fail_fn(state, job, partial, reason) -> plan``, the failure record of a trial that timed out or
  raised (``partial`` may be None);

and calls ``on_result(job, plan)`` in the parent for every trial, in the order trials finish.

``workers = 0`` runs in this process (a SIGALRM watchdog stops a trial past ``timeout`` where
signals are available). ``workers >= 1`` starts that many ``spawn`` processes, each with its own
state and therefore its own simulator clients; a trial past ``timeout`` gets its worker killed and
replaced, and is recorded as failed, so no trial is ever left hanging. Workers ignore SIGINT: on
Ctrl-C the parent terminates them and re-raises, and since only the parent writes files (atomically,
``planio.write_text_atomic``) nothing half-written is left behind.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import signal
import time
import traceback
from collections.abc import Callable, Sequence
from multiprocessing.connection import wait
from typing import Any


class TrialTimeout(BaseException):
    """Raised inside an in-process trial by the watchdog. A BaseException, as KeyboardInterrupt is: code
    that tolerates failures with ``except Exception`` (trimesh's graph back-ends, a qhull fallback)
    must not swallow it when the alarm strikes there, or the trial runs on past its timeout."""


def default_workers() -> int:
    """The number of cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


def _worker(conn, init_fn, init_args) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent decides when to stop
    state = init_fn(*init_args)
    while True:
        try:
            msg = conn.recv()
        except EOFError:
            return
        if msg is None:
            return
        index, job = msg

        def report(partial, index=index):
            conn.send(("partial", index, partial))

        try:
            plan = state["run_fn"](state, job, report)
            conn.send(("done", index, plan))
        except Exception as exc:  # recorded as a failed trial by the parent
            conn.send(("error", index, f"{exc.__class__.__name__}: {exc}", traceback.format_exc()))


class _Slot:
    def __init__(self, ctx, init_fn, init_args):
        self.parent, child = ctx.Pipe()
        self.proc = ctx.Process(target=_worker, args=(child, init_fn, init_args), daemon=True)
        self.proc.start()
        child.close()
        self.job: tuple[int, Any] | None = None
        self.deadline = float("inf")
        self.partial = None

    def kill(self) -> None:
        if self.proc.is_alive():
            self.proc.kill()
        self.proc.join(timeout=5)
        self.parent.close()


def run_batch(jobs: Sequence[Any], *, init_fn: Callable, init_args: tuple, fail_fn: Callable,
              on_result: Callable[[Any, dict], None], workers: int = 0, timeout: float | None = None) -> None:
    """Run ``jobs`` (see the module docstring); ``init_fn``'s state must hold ``run_fn`` under ``"run_fn"``."""
    if workers <= 0:
        _run_here(jobs, init_fn, init_args, fail_fn, on_result, timeout)
    else:
        _run_pool(jobs, init_fn, init_args, fail_fn, on_result, workers, timeout)


def _run_here(jobs, init_fn, init_args, fail_fn, on_result, timeout) -> None:
    state = init_fn(*init_args)
    run_fn = state["run_fn"]
    alarm = timeout is not None and hasattr(signal, "setitimer")
    for job in jobs:
        partial: list = [None]

        def report(p, partial=partial):
            partial[0] = p

        def on_alarm(signum, frame):
            raise TrialTimeout()

        old = signal.signal(signal.SIGALRM, on_alarm) if alarm else None
        try:
            if alarm:
                signal.setitimer(signal.ITIMER_REAL, float(timeout))
            plan = run_fn(state, job, report)
        except TrialTimeout:
            plan = fail_fn(state, job, partial[0], f"trial timeout: stopped after {timeout:g} s")
        except Exception as exc:
            plan = fail_fn(state, job, partial[0], f"error: {exc.__class__.__name__}: {exc}")
        finally:
            if alarm:
                signal.setitimer(signal.ITIMER_REAL, 0)
                signal.signal(signal.SIGALRM, old)
        on_result(job, plan)


def _run_pool(jobs, init_fn, init_args, fail_fn, on_result, workers, timeout) -> None:
    ctx = mp.get_context("spawn")
    pending = list(enumerate(jobs))[::-1]
    slots: list[_Slot] = []
    local: dict[str, Any] = {}

    def parent_state():  # for failure records of killed trials
        if "state" not in local:
            local["state"] = init_fn(*init_args)
        return local["state"]

    try:
        slots = [_Slot(ctx, init_fn, init_args) for _ in range(min(workers, len(jobs)))]
        while pending or any(s.job is not None for s in slots):
            for s in slots:
                if s.job is None and pending:
                    s.job = pending.pop()
                    s.partial = None
                    s.deadline = time.monotonic() + timeout if timeout is not None else float("inf")
                    s.parent.send(s.job)
            busy = [s for s in slots if s.job is not None]
            now = time.monotonic()
            wait_for = max(0.0, min(s.deadline for s in busy) - now) if busy else 0.0
            ready = wait([s.parent for s in busy] + [s.proc.sentinel for s in busy],
                         timeout=min(wait_for, 3600.0))
            for k, s in enumerate(slots):
                if s.job is None:
                    continue
                index, job = s.job
                if s.parent in ready:
                    try:
                        msg = s.parent.recv()
                    except (EOFError, OSError):
                        msg = ("died",)
                    if msg[0] == "partial":
                        s.partial = msg[2]
                        continue
                    if msg[0] == "done":
                        plan = msg[2]
                    elif msg[0] == "error":
                        plan = fail_fn(parent_state(), job, s.partial, f"error: {msg[2]}")
                    else:
                        plan = _replace(slots, k, ctx, init_fn, init_args, fail_fn, parent_state, job, s.partial,
                                        f"worker process died (exit code {s.proc.exitcode})", bool(pending))
                    slots[k].job = None
                    on_result(job, plan)
                elif s.proc.sentinel in ready and not s.parent.poll():
                    plan = _replace(slots, k, ctx, init_fn, init_args, fail_fn, parent_state, job, s.partial,
                                    f"worker process died (exit code {s.proc.exitcode})", bool(pending))
                    on_result(job, plan)
                elif time.monotonic() >= s.deadline:
                    plan = _replace(slots, k, ctx, init_fn, init_args, fail_fn, parent_state, job, s.partial,
                                    f"trial timeout: stopped after {timeout:g} s", bool(pending))
                    on_result(job, plan)
    finally:
        for s in slots:
            try:
                if s.job is None and s.proc.is_alive():
                    s.parent.send(None)
            except (OSError, ValueError):
                pass
        for s in slots:
            if s.job is not None:
                s.kill()
            else:
                s.proc.join(timeout=2)
                s.kill()


def _replace(slots, k, ctx, init_fn, init_args, fail_fn, parent_state, job, partial, reason, respawn) -> dict:
    """Kill slot ``k``'s worker (a fresh one takes its place when trials remain); the failure plan of its trial."""
    slots[k].kill()
    slots[k].job = None
    plan = fail_fn(parent_state(), job, partial, reason)
    if respawn:
        slots[k] = _Slot(ctx, init_fn, init_args)
    return plan
