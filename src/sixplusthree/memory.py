"""Process memory setting for the batch studies: keep freed memory in the process for reuse.

glibc hands blocks above 128 KB back to the kernel when they are freed (``mmap`` blocks, and
the top of the heap beyond its trim threshold), so a batch routine that allocates and frees
tens of MB per call (the collision bounds of 5000 configurations: about 35 MB) takes a page
fault on every 4 KB page of it on every call: 8,629 minor faults per call, about 30 % of the
fast collision route's time on this machine (10.0 against 7.1 us per configuration, measured
with ``resource.getrusage`` and ``analysis/bench_workspace.py``). :func:`keep_freed_memory`
raises both thresholds (``mallopt``) so that freed blocks stay in the process and the next call
reuses them.

It changes the whole process, so the library does not call it on import: the command line, the
workspace study workers and the design-sweep tasks call it; a script that runs the studies in
its own process may call it too. Elsewhere than glibc it does nothing. The cost is memory: up
to ``LIMIT`` of freed blocks stay mapped.
"""

from __future__ import annotations

import ctypes
import sys

#: bytes: blocks up to this size come from the heap, and up to this much freed memory stays
LIMIT = 256 << 20
_M_TRIM_THRESHOLD = -1
_M_MMAP_THRESHOLD = -3
_done = False


def keep_freed_memory() -> bool:
    """Set glibc's mmap and trim thresholds to ``LIMIT`` (once per process); True when set."""
    global _done
    if _done:
        return True
    # glibc by its soname on Linux: find_library imports ctypes.util and runs ldconfig (~20 ms per command)
    mallopt = None
    for find in ((lambda: "libc.so.6") if sys.platform.startswith("linux") else _find_libc, _find_libc):
        try:
            name = find()
            mallopt = ctypes.CDLL(name).mallopt if name else None
        except (OSError, AttributeError):
            mallopt = None
        if mallopt is not None:
            break
    if mallopt is None:
        return False
    _done = bool(mallopt(_M_MMAP_THRESHOLD, LIMIT)) and bool(mallopt(_M_TRIM_THRESHOLD, LIMIT))
    return _done


def _find_libc() -> str | None:
    import ctypes.util

    return ctypes.util.find_library("c")
