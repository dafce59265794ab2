"""Baking an asset library across a Ray cluster: one task per asset.

>>> import curvbake.ray
>>> summary = curvbake.ray.bake_library(["assets/"], "baked/", address="auto", preset="auto")  # doctest: +SKIP

or from a shell (``--address auto`` joins a running cluster, ``ray://host:10001`` a remote one;
without it a local cluster is started)::

    python -m curvbake.ray assets/ --out-dir baked/ --address auto --max-memory 4G

Each asset is one Ray task (``max_retries`` for crashed workers) that runs :func:`curvbake.bake`
into ``out_dir/<stem>.glb`` (``.gltf`` for a .gltf input), exactly as ``curvbake bake --out-dir``
names and writes it, so the outputs are byte-identical to the CLI's. A bad asset fails alone
and is named in the summary. Each task asks Ray for ``memory=`` (the ``max_memory`` bytes) and
passes ``max_memory`` to curvbake, which refuses a bake estimated to need more before allocating.

Resumable: every finished asset is appended to ``out_dir/curvbake-manifest.jsonl`` (one JSON
object a line) under a key of its content (the input's bytes and those of the files it
references) and the options; a re-run skips assets whose key is recorded as baked and whose output
is still there, so a killed driver is re-run to complete only the missing ones.

Ray is imported only when a bake starts (``pip install ray``).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import sys
import time
from typing import Any, Dict, Iterable, List, Optional

import curvbake
from curvbake import _curvbake

MANIFEST = "curvbake-manifest.jsonl"
DEFAULT_MAX_MEMORY = "2G"


def _sha256_file(path: str, h: "hashlib._Hash") -> None:
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)


def content_key(path: str, options: Dict[str, Any]) -> str:
    """The manifest key of one asset: SHA-256 over the curvbake version, the options (sorted JSON)
    and the bytes of the input and of every relative URI file (buffers, images) a .gltf names."""
    h = hashlib.sha256()
    h.update(curvbake.__version__.encode())
    h.update(json.dumps(options, sort_keys=True, default=str).encode())
    _sha256_file(path, h)
    if path.lower().endswith(".gltf"):
        try:
            with open(path, "rb") as f:
                doc = json.load(f)
            uris = [x.get("uri") for k in ("buffers", "images") for x in doc.get(k, []) if isinstance(x, dict)]
        except (OSError, ValueError, AttributeError):
            uris = []
        for u in uris:
            if isinstance(u, str) and not u.startswith("data:") and "://" not in u:
                p = os.path.join(os.path.dirname(path), u)
                h.update(u.encode())
                if os.path.isfile(p):
                    _sha256_file(p, h)
    return h.hexdigest()


def read_manifest(out_dir: str) -> Dict[str, dict]:
    """Baked entries of ``out_dir``'s manifest by key (a torn last line from a killed driver is
    ignored; a later entry for a key replaces an earlier one)."""
    done: Dict[str, dict] = {}
    path = os.path.join(out_dir, MANIFEST)
    if not os.path.exists(path):
        return done
    with open(path, "r", encoding="utf-8") as f:
        for line in f:
            try:
                e = json.loads(line)
            except ValueError:
                continue
            if isinstance(e, dict) and "key" in e:
                done[e["key"]] = e
    return done


def _bake_task(input: str, output: str, options: Dict[str, Any]) -> dict:
    """One asset (runs in a Ray worker): the summary entry of ``curvbake bake --out-dir``."""
    t = time.perf_counter()
    entry: Dict[str, Any] = {"input": input, "output": output}
    try:
        report = curvbake.bake(input, output, **options)
        entry.update(status="ok", baked=report["baked"], skipped=report["skipped"], warnings=report["warnings"])
    except curvbake.CurvbakeError as e:
        entry.update(status="failed", error=str(e), kind=type(e).__name__)
        entry.pop("output")
    entry["seconds"] = time.perf_counter() - t
    return entry


def _memory_bytes(max_memory: Any) -> int:
    s = str(max_memory).strip().upper()
    units = {"K": 1 << 10, "M": 1 << 20, "G": 1 << 30, "T": 1 << 40}
    mult = 1
    if s and s[-1] in units:
        mult, s = units[s[-1]], s[:-1]
    try:
        n = float(s) * mult
    except ValueError:
        raise curvbake.UsageError(f"--max-memory must be a size such as 512M or 4G, got {max_memory!r}") from None
    if not n > 0:
        raise curvbake.UsageError(f"--max-memory must be positive, got {max_memory!r}")
    return int(n)


def bake_library(
    inputs: Iterable[str],
    out_dir: str,
    *,
    address: Optional[str] = None,
    max_memory: Any = DEFAULT_MAX_MEMORY,
    retries: int = 2,
    progress: bool = True,
    init: Optional[Dict[str, Any]] = None,
    **options: Any,
) -> dict:
    """Bakes every input (files; folders: their .gltf/.glb/.obj files) into ``out_dir`` on Ray.

    Args:
        inputs: files and folders, as ``curvbake bake INPUT... --out-dir``.
        out_dir: output folder (created); holds the outputs and ``curvbake-manifest.jsonl``.
        address: the cluster to join (``"auto"``, ``"ray://host:10001"``); ``None``: the one this
            process is already connected to, else a new local one (``init`` are ``ray.init``'s
            arguments then, e.g. ``{"num_cpus": 2}``).
        max_memory: memory one task may use (``"4G"`` or bytes): Ray's ``memory=`` resource of each
            task and curvbake's ``max_memory`` limit.
        retries: Ray's ``max_retries`` for a task whose worker died (a crash, an OOM kill).
        progress: print ``baked k/N`` lines on stderr.
        **options: the bake's options, as :func:`curvbake.bake` (e.g. ``preset="fast"``).

    Returns the summary, shaped like ``curvbake bake --out-dir --summary``: ``inputs``, ``ok``,
    ``failed``, ``skipped`` (already baked by an earlier run), ``seconds_total`` and ``files``
    (one entry per input in input order: ``status`` ``"ok"``, ``"failed"`` (with ``error``) or
    ``"skipped"``).
    """
    import ray  # lazily: the package works without Ray

    start = time.perf_counter()
    if "report" in options:
        raise curvbake.UsageError("--report is per file; the summary has every file's result")
    task_options = dict(options, max_memory=str(max_memory), threads=options.get("threads", 1))
    mem = _memory_bytes(max_memory)
    files = [str(p) for p in _curvbake.expand_inputs([os.fspath(p) for p in inputs])]
    os.makedirs(out_dir, exist_ok=True)
    outputs = [str(_curvbake.output_for(p, out_dir)) for p in files]
    if len(set(outputs)) != len(outputs):
        seen: Dict[str, str] = {}
        for i, o in zip(files, outputs):
            if o in seen:
                raise curvbake.UsageError(f"{i}: its output {o} is also the output of {seen[o]}; bake them into different folders")
            seen[o] = i
    key_options = {k: v for k, v in task_options.items() if k != "threads"}
    keys = [content_key(p, key_options) for p in files]
    done = read_manifest(out_dir)
    entries: List[Optional[dict]] = [None] * len(files)
    todo = []
    for k, (key, out) in enumerate(zip(keys, outputs)):
        e = done.get(key)
        if e and e.get("status") == "ok" and e.get("output") == out and os.path.exists(out):
            entries[k] = {"input": files[k], "output": out, "status": "skipped"}
        else:
            todo.append(k)

    if todo:
        if not ray.is_initialized():
            ray.init(address=address, **(init or {}))
        remote = ray.remote(_bake_task).options(max_retries=retries, memory=mem, num_cpus=1)
        pending = {remote.remote(files[k], outputs[k], task_options): k for k in todo}
        manifest = open(os.path.join(out_dir, MANIFEST), "a", encoding="utf-8")
        finished = 0
        try:
            while pending:
                ready, _ = ray.wait(list(pending), num_returns=1)
                for ref in ready:
                    k = pending.pop(ref)
                    try:
                        e = ray.get(ref)
                    except Exception as err:  # the worker died max_retries + 1 times
                        e = {"input": files[k], "status": "failed", "kind": type(err).__name__,
                             "error": f"{files[k]}: the task failed after {retries} retries: {err}".splitlines()[0]}
                    entries[k] = e
                    manifest.write(json.dumps(dict(e, key=keys[k])) + "\n")
                    manifest.flush()
                    finished += 1
                    if progress:
                        failed = sum(1 for x in entries if x and x["status"] == "failed")
                        print(f"curvbake.ray: baked {finished}/{len(todo)} ({failed} failed)", file=sys.stderr, flush=True)
        finally:
            manifest.close()

    files_out = [e for e in entries if e is not None]
    failed = [e for e in files_out if e["status"] == "failed"]
    return {
        "inputs": len(files),
        "ok": sum(1 for e in files_out if e["status"] == "ok"),
        "failed": len(failed),
        "skipped": sum(1 for e in files_out if e["status"] == "skipped"),
        "seconds_total": time.perf_counter() - start,
        "files": files_out,
    }


def main(argv: Optional[List[str]] = None) -> int:
    """``python -m curvbake.ray IN... --out-dir DIR [--address A] [--max-memory 4G] [bake flags]``."""
    ap = argparse.ArgumentParser(prog="python -m curvbake.ray", description="Bake an asset library across a Ray cluster (one task per asset).")
    ap.add_argument("inputs", nargs="+", help="files and folders (their .gltf/.glb/.obj files)")
    ap.add_argument("--out-dir", required=True, help="output folder (and its resumable manifest)")
    ap.add_argument("--address", help="cluster address (auto, ray://host:10001); default: a new local cluster")
    ap.add_argument("--num-cpus", type=int, help="CPUs of a new local cluster")
    ap.add_argument("--max-memory", default=DEFAULT_MAX_MEMORY, help="memory per task (default %(default)s)")
    ap.add_argument("--retries", type=int, default=2, help="retries of a task whose worker died")
    ap.add_argument("--summary", help="write the JSON summary here instead of stdout")
    ap.add_argument("--preset")
    ap.add_argument("--method")
    ap.add_argument("--rings", type=int)
    ap.add_argument("--normalize")
    ap.add_argument("--pack")
    ap.add_argument("--attribute")
    ap.add_argument("--principal", action="store_true", default=None)
    ap.add_argument("--effects")
    ap.add_argument("-q", "--quiet", action="store_true")
    a = ap.parse_args(argv)
    flags = {k: getattr(a, k) for k in ("preset", "method", "rings", "normalize", "pack", "attribute", "principal", "effects")}
    flags = {k: v for k, v in flags.items() if v is not None}
    init = {"num_cpus": a.num_cpus} if a.num_cpus else None
    try:
        s = bake_library(a.inputs, a.out_dir, address=a.address, max_memory=a.max_memory,
                         retries=a.retries, progress=not a.quiet, init=init, **flags)
    except curvbake.CurvbakeError as e:
        print(f"curvbake: error: {e}", file=sys.stderr)
        return 2
    text = json.dumps(s, indent=2) + "\n"
    if a.summary:
        with open(a.summary, "w", encoding="utf-8") as f:
            f.write(text)
    else:
        sys.stdout.write(text)
    for e in s["files"]:
        if e["status"] == "failed":
            print(f"curvbake: error: {e['error']}", file=sys.stderr)
    return 1 if s["failed"] else 0


if __name__ == "__main__":
    sys.exit(main())
