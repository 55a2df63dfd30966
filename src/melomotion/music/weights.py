"""Trained weights that ship inside packages from the registry, read without their frameworks.

- :func:`read_state_dict` reads a PyTorch ``state_dict`` file (the zip format of
  ``torch.save`` since PyTorch 1.6: ``<root>/data.pkl`` names each tensor's storage, dtype,
  offset, shape and strides; the raw little-endian storages are ``<root>/data/<key>``) into NumPy
  arrays, without importing torch. The unpickler admits only what a state dict contains (an
  ordered dict of tensors); anything else is refused, so a hostile file cannot run code.
- :func:`onnx_session` opens an ONNX model with onnxruntime on one thread, once per process.
- :func:`package_file` finds a file inside an installed distribution without importing it (the
  packages that carry the weights import TensorFlow or torch at import time).
- :func:`loading` prints a progress line to stderr when loading a model takes over a second
  (a fresh machine, a cold disk), and then the time it took, so the wait is explained.

Format facts: PyTorch's serialization notes (``torch/serialization.py``, "zipfile format") and
the pickle protocol's persistent IDs (``('storage', storage_type, key, location, numel)``).
"""

from __future__ import annotations

import importlib.util
import pickle
import sys
import time
import zipfile
from collections import OrderedDict
from contextlib import contextmanager
from pathlib import Path

_DTYPES = {
    "FloatStorage": "<f4",
    "DoubleStorage": "<f8",
    "HalfStorage": "<f2",
    "LongStorage": "<i8",
    "IntStorage": "<i4",
    "ShortStorage": "<i2",
    "CharStorage": "i1",
    "ByteStorage": "u1",
    "BoolStorage": "?",
}
MAX_WEIGHTS_BYTES = 64 << 20  # the models read here are a few MB
_SESSIONS: dict[str, object] = {}


class WeightsError(Exception):
    """A weights file that is not what it should be."""


def _rebuild_tensor(storage, offset, size, stride, *_rest):
    import numpy as np

    size, stride = tuple(int(s) for s in size), tuple(int(s) for s in stride)
    n = 1 + sum((s - 1) * st for s, st in zip(size, stride, strict=True)) if size else 1
    if offset < 0 or offset + n > len(storage):
        raise WeightsError("a tensor reaches outside its storage")
    item = storage.itemsize
    view = np.lib.stride_tricks.as_strided(
        storage[offset:], shape=size, strides=[s * item for s in stride]
    )
    return np.array(view)


def read_state_dict(path: str | Path) -> dict:
    """A PyTorch state dict file as ``{name: numpy array}`` (see the module docstring)."""
    import numpy as np

    path = Path(path)
    try:
        z = zipfile.ZipFile(path)
    except (OSError, zipfile.BadZipFile) as exc:
        raise WeightsError(f"{path}: not a PyTorch zip archive ({exc})") from None
    with z:
        names = z.namelist()
        pkl = [n for n in names if n.endswith("/data.pkl")]
        if len(pkl) != 1:
            raise WeightsError(f"{path}: no data.pkl in the archive")
        root = pkl[0][: -len("/data.pkl")]
        if sum(i.file_size for i in z.infolist()) > MAX_WEIGHTS_BYTES:
            raise WeightsError(f"{path}: larger than {MAX_WEIGHTS_BYTES >> 20} MB")

        class _Unpickler(pickle.Unpickler):
            def find_class(self, module, name):
                if (module, name) == ("collections", "OrderedDict"):
                    return OrderedDict
                if (module, name) == ("torch._utils", "_rebuild_tensor_v2"):
                    return _rebuild_tensor
                if module == "torch" and name in _DTYPES:
                    return name
                raise WeightsError(f"{path}: refusing to load {module}.{name}")

            def persistent_load(self, pid):
                if not (isinstance(pid, tuple) and len(pid) >= 3 and pid[0] == "storage"):
                    raise WeightsError(f"{path}: unexpected persistent id")
                kind, key = pid[1], str(pid[2])
                if kind not in _DTYPES:
                    raise WeightsError(f"{path}: unsupported storage {kind}")
                return np.frombuffer(z.read(f"{root}/data/{key}"), dtype=_DTYPES[kind])

        with z.open(pkl[0]) as f:
            state = _Unpickler(f).load()
    if not isinstance(state, dict):
        raise WeightsError(f"{path}: not a state dict")
    return dict(state)


def package_file(dist: str, relative: str) -> Path | None:
    """``relative`` inside the installed top-level package ``dist``, found without importing it;
    None if the package or the file is missing."""
    try:
        spec = importlib.util.find_spec(dist)
    except (ImportError, ValueError):
        return None
    if spec is None or not spec.submodule_search_locations:
        return None
    for folder in spec.submodule_search_locations:
        p = Path(folder) / relative
        if p.is_file():
            return p
    return None


@contextmanager
def loading(what: str, after_s: float = 1.0):
    """Say on stderr that ``what`` is loading if it takes longer than ``after_s`` (the first run
    on a fresh machine, a cold disk), then how long it took; silent when it is quick."""
    import threading

    t0 = time.perf_counter()
    said = threading.Event()

    def say():
        if sys.stderr is not None:
            print(f"loading {what} (first run; cached afterwards) ...", file=sys.stderr, flush=True)
        said.set()

    timer = threading.Timer(after_s, say)
    timer.daemon = True
    timer.start()
    try:
        yield
    finally:
        timer.cancel()
        if said.is_set() and sys.stderr is not None:
            print(f"loaded {what} in {time.perf_counter() - t0:.1f} s", file=sys.stderr, flush=True)


def onnx_session(path: Path):
    """An onnxruntime session for the model at ``path`` on one thread, opened once per process."""
    key = str(path)
    if key not in _SESSIONS:
        import onnxruntime as ort

        opts = ort.SessionOptions()
        opts.intra_op_num_threads = 1
        opts.inter_op_num_threads = 1
        opts.log_severity_level = 3
        _SESSIONS[key] = ort.InferenceSession(key, opts, providers=["CPUExecutionProvider"])
    return _SESSIONS[key]
