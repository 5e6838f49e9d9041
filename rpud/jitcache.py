"""numba's on-disk kernel cache kept per digest of the sources a stage's kernels are built from.

numba (0.68) keys a cached kernel on the modification stamp of the kernel's OWN source file. A
kernel that inlines or calls a compiled function of another file (chips' pair pass in
`kernels/forces.py` inlines the contact law of `kernels/contact.py`; impact's event kernel calls
`lcp.py` and freezes the constants of `model.py`) keeps running its cached old machine code after
that other file changes, until its own file is touched. Found 2026-12-25 (docs/performance.md):
a contact law edited in contact.py ran the old one through forces.py's cache, in a checkout
updated by hand - `git pull`, `git checkout` and an editable install all do that.

So each stage's cache-enabled kernels are compiled with numba's cache directory set to a folder
of its own, named by the SHA-256 of the sources its kernels are built from (`cache_folder`):
any change to any of them gives a new, empty folder, and the kernels are compiled afresh once.
numba itself still keys the entries inside on the function and its types, and separates
checkouts by their path. The folders live under $NUMBA_CACHE_DIR if it is set, else
~/.cache/rpud/numba; an old folder is never read again and can be deleted. If the folder
cannot be written, numba falls back to its own places (the kernel's __pycache__).
"""
from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numba


def sources_digest(files) -> str:
    """SHA-256 (hex, first 16) of the given files' names and bytes, in sorted order."""
    h = hashlib.sha256()
    for p in sorted(Path(f).resolve() for f in files):
        h.update(p.name.encode())
        h.update(p.read_bytes())
    return h.hexdigest()[:16]


def cache_folder(name: str, files) -> str:
    """The cache folder of the kernels of `name` built from `files` (module docstring)."""
    base = os.environ.get("NUMBA_CACHE_DIR") or str(Path.home() / ".cache" / "rpud" / "numba")
    return str(Path(base) / f"{name}-{sources_digest(files)}")


def jit(folder: str, **options):
    """numba.njit(**options) as a decorator; with cache=True the kernel's cache goes to `folder`
    (numba reads its cache directory when a kernel is decorated, so it is set around that)."""
    def decorate(fn):
        if not options.get("cache"):
            return numba.njit(**options)(fn)
        before = numba.config.CACHE_DIR
        numba.config.CACHE_DIR = folder
        try:
            return numba.njit(**options)(fn)
        finally:
            numba.config.CACHE_DIR = before
    return decorate
