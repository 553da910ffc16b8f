"""Stimuli as immutable files for a static server or CDN: ``<stimulus_id>.glb`` in ``JITTERLAB_STIMULI_DIR``.

``jitterlab publish`` writes each file once (write, then rename: a reader never sees half a file). A stimulus id
names one content for good: a bundle that would put other bytes under an existing name is refused, so the files can
be cached as immutable. The API then answers from the file (gunicorn sends it with ``sendfile``, no Python copy), or,
with ``JITTERLAB_STIMULI_ACCEL`` set to an internal location of the reverse proxy (nginx ``X-Accel-Redirect``),
only notes the fetch and lets the proxy send the bytes.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

from server.bundle import Bundle, BundleError

ENV_DIR = "JITTERLAB_STIMULI_DIR"
ENV_ACCEL = "JITTERLAB_STIMULI_ACCEL"


def stimuli_dir(config: dict | None = None) -> Path | None:
    value = (config or {}).get("STIMULI_DIR") or os.environ.get(ENV_DIR)
    return Path(value) if value else None


def export(bundle: Bundle, directory: Path) -> int:
    """Write the bundle's stimuli into ``directory``; returns how many files were new.

    Raises
    ------
    BundleError
        When a file of the same name holds other bytes (its name would no longer be content-stable).
    """
    directory.mkdir(parents=True, exist_ok=True)
    written = 0
    for sid, (_, data) in sorted(bundle.stimuli.items()):
        path = directory / f"{sid}.glb"
        if path.exists():
            if hashlib.sha256(path.read_bytes()).hexdigest() != hashlib.sha256(data).hexdigest():
                raise BundleError(f"{path}: holds other bytes than stimulus {sid} of {bundle.path}; a stimulus name "
                                  "must keep its content (caches hold it as immutable): build the bundle anew")
            continue
        tmp = path.with_suffix(f".tmp-{os.getpid()}")
        tmp.write_bytes(data)
        os.replace(tmp, path)
        written += 1
    return written
