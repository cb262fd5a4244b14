"""Imported by the fork server of ``--jobs`` (:mod:`validate.workers`) after the modules it
preloads, and nowhere else: it moves every object imported so far into the garbage
collector's permanent generation (:func:`gc.freeze`).

A worker forked from the server shares the server's memory copy-on-write. When the worker's
collector runs, it would walk (and so write to) every object the server imported, copying
those pages into the worker; frozen, they are left alone. Measured: a worker's first run
0.71-0.75 s without, 0.58-0.62 s with (the next runs 0.26-0.27 s either way).
"""

from __future__ import annotations

import gc

gc.collect()
gc.freeze()
