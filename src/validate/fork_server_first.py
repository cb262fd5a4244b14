"""Imported first by the fork server of ``--jobs`` (:mod:`validate.workers`), before the
modules it preloads, and nowhere else: the server and the workers it forks ignore Ctrl-C.

The terminal sends SIGINT to every process of the command's group. The command itself stops
on it and ends its workers (:func:`validate.campaign.executors.worker_pool`); a server that
took it during its preload printed a traceback of the import it was in, and a worker one of
the run it was computing. The server starts with SIGINT blocked
(:func:`validate.workers.start_early`), for the imports before this module's; it unblocks it
once it is ignored (one pending meanwhile is then discarded).
"""

from __future__ import annotations

import signal

signal.signal(signal.SIGINT, signal.SIG_IGN)
if hasattr(signal, "pthread_sigmask"):  # started with SIGINT blocked (workers.start_early)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
