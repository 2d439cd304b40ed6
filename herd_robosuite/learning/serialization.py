"""Tensor-only files: safetensors with a JSON description, written atomically.

A pickle can run arbitrary code when loaded, so nothing in this package ever
unpickles a user's file: policies and checkpoints are safetensors files whose
header carries a JSON description (layout, normalisation, hidden sizes, training
state). A pickle or ``torch.save`` file handed to a loader is refused with an
error that says so.
"""
from __future__ import annotations

import json
import os
import struct
import tempfile
from pathlib import Path

import torch
from safetensors import SafetensorError
from safetensors.torch import load_file, save_file

META_KEY = "herd_robosuite"


def _describe_non_safetensors(head: bytes) -> str | None:
    if head[:2] == b"PK":
        return "a zip archive (the format of torch.save, which stores a pickle)"
    if head[:1] == b"\x80":
        return "a Python pickle"
    return None


def write_json(path: str | os.PathLike, data, indent: int = 2) -> Path:
    """Write ``data`` as JSON to ``path`` atomically: a reader sees the old file or the new one, never half of one."""
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(data, indent=indent) + "\n")
    os.replace(tmp, path)
    return path


def write_tensors(path: str | os.PathLike, tensors: dict[str, torch.Tensor], meta: dict) -> Path:
    """Write ``tensors`` and the JSON-serialisable ``meta`` to ``path`` atomically.

    The file is written beside its destination, flushed to disk and moved into
    place with ``os.replace``: a reader (or a resumed run) sees the old file or
    the new one, never half of one.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    ready = {name: t.detach().cpu().contiguous() for name, t in tensors.items()}
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)  # mkstemp's 0600 would make shipped policies unreadable to others
    try:
        save_file(ready, tmp, metadata={META_KEY: json.dumps(meta)})
        with open(tmp, "rb") as handle:
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return path


def read_tensors(path: str | os.PathLike, kind: str) -> tuple[dict[str, torch.Tensor], dict]:
    """Read a file written by :func:`write_tensors`; ``kind`` names what is expected
    (``"policy"``, ``"checkpoint"``) for the error messages and is checked against
    the file's own description."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no {kind} file at {path}")
    with open(path, "rb") as handle:
        head = handle.read(16)
    # A safetensors file opens with the length of its JSON header, then the header's "{".
    looks_safetensors = len(head) >= 9 and head[8:9] == b"{" and struct.unpack("<Q", head[:8])[0] <= os.path.getsize(path)
    if not looks_safetensors:
        other = _describe_non_safetensors(head)
        if other is not None:
            raise ValueError(
                f"{path} is {other}, not a safetensors {kind}; refusing to unpickle it "
                f"(loading a pickle can run arbitrary code). Save {kind}s with herd_robosuite's own writer."
            )
        raise ValueError(f"{path} is not a safetensors {kind} file (no safetensors header)")
    try:
        tensors = load_file(str(path))
        from safetensors import safe_open

        with safe_open(str(path), framework="pt") as handle:
            header = handle.metadata() or {}
    except SafetensorError as err:
        raise ValueError(f"{path} is not a readable safetensors {kind} file: {err}") from err
    if META_KEY not in header:
        raise ValueError(f"{path} is a safetensors file without herd_robosuite's description; not a {kind}")
    meta = json.loads(header[META_KEY])
    if meta.get("kind") != kind:
        raise ValueError(f"{path} holds a {meta.get('kind')!r}, expected a {kind!r}")
    return tensors, meta
