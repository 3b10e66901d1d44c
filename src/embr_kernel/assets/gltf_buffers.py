"""A glTF's bytes as arrays: buffers (GLB chunk, data URI or file beside it), buffer views, typed and
normalised accessors (sparse ones too), and images; every index and length checked against the file."""

from __future__ import annotations

import base64
import io
from pathlib import Path
from typing import Any, NoReturn

import numpy as np
import pygltflib

from embr_kernel.core.errors import AssetError

_COMPONENTS: dict[int, type[np.number[Any]]] = {
    5120: np.int8,
    5121: np.uint8,
    5122: np.int16,
    5123: np.uint16,
    5125: np.uint32,
    5126: np.float32,
}
_WIDTH = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}
_NORMALIZED_SCALE: dict[type[np.number[Any]], float] = {
    np.int8: 127.0,
    np.uint8: 255.0,
    np.int16: 32767.0,
    np.uint16: 65535.0,
}


# -- reading ------------------------------------------------------------------


class GltfBuffers:
    """Reads a parsed glTF's binary data; a broken reference is an :class:`AssetError` naming it."""

    def __init__(self, gltf: pygltflib.GLTF2, path: Path):
        self.gltf, self.path, self.source = gltf, path, str(path)
        self._blob = gltf.binary_blob() if path.suffix.lower() == ".glb" else None
        self._buffers: dict[int, bytes] = {}

    def fail(self, message: str) -> NoReturn:
        raise AssetError(self.source, message)

    # buffers and accessors
    def buffer(self, index: int) -> bytes:
        if index not in self._buffers:
            buffer = self.gltf.buffers[index]
            if buffer.uri is None:
                if self._blob is None:
                    self.fail(f"buffer {index} has no uri and there is no GLB binary chunk")
                self._buffers[index] = self._blob
            elif buffer.uri.startswith("data:"):
                self._buffers[index] = base64.b64decode(buffer.uri.split(",", 1)[1])
            else:
                try:
                    self._buffers[index] = (self.path.parent / buffer.uri).read_bytes()
                except OSError as error:
                    self.fail(f"buffer {index}: cannot read {buffer.uri}: {error.strerror}")
        return self._buffers[index]

    def view_bytes(self, index: int) -> tuple[bytes, int, int | None]:
        view = self.gltf.bufferViews[index]
        data = self.buffer(view.buffer)
        start = view.byteOffset or 0
        if start + view.byteLength > len(data):
            self.fail(f"bufferView {index} runs past the end of its buffer")
        return data, start, view.byteStride

    def accessor(self, index: int) -> np.ndarray:
        try:
            accessor = self.gltf.accessors[index]
        except (IndexError, TypeError):
            self.fail(f"accessor {index} does not exist")
        dtype = _COMPONENTS.get(accessor.componentType)
        width = _WIDTH.get(accessor.type)
        if dtype is None or width is None:
            self.fail(f"accessor {index} has an unsupported component type or type")
        count = accessor.count
        if accessor.bufferView is None:
            values = np.zeros((count, width), dtype=dtype)
        else:
            data, start, stride = self.view_bytes(accessor.bufferView)
            start += accessor.byteOffset or 0
            item = np.dtype(dtype).itemsize * width
            stride = stride or item
            needed = start + stride * (count - 1) + item if count else start
            if needed > len(data):
                self.fail(f"accessor {index} reads past the end of its buffer")
            raw = np.frombuffer(data, dtype=np.uint8, count=needed - start, offset=start)
            if stride == item:
                values = raw.view(dtype).reshape(count, width).copy()
            else:
                rows = np.lib.stride_tricks.as_strided(raw, shape=(count, item), strides=(stride, 1))
                values = rows.copy().view(dtype).reshape(count, width)
        if accessor.sparse is not None:
            sparse = accessor.sparse
            idx_data, idx_start, _ = self.view_bytes(sparse.indices.bufferView)
            idx_type = _COMPONENTS[sparse.indices.componentType]
            indices = np.frombuffer(
                idx_data, dtype=idx_type, count=sparse.count, offset=idx_start + (sparse.indices.byteOffset or 0)
            )
            val_data, val_start, _ = self.view_bytes(sparse.values.bufferView)
            replacement = np.frombuffer(
                val_data, dtype=dtype, count=sparse.count * width, offset=val_start + (sparse.values.byteOffset or 0)
            ).reshape(-1, width)
            if indices.size and indices.max() >= count:
                self.fail(f"accessor {index}: a sparse index is out of range")
            values = values.copy()
            values[indices.astype(np.intp)] = replacement
        values = (
            values.astype(np.float64) / _NORMALIZED_SCALE[dtype]
            if accessor.normalized and dtype in _NORMALIZED_SCALE
            else values
        )
        return values[:, 0] if width == 1 else values

    # nodes

    def image(self, index: int) -> np.ndarray:
        from PIL import Image

        image = self.gltf.images[index]
        if image.bufferView is not None:
            data, start, _ = self.view_bytes(image.bufferView)
            raw = data[start : start + self.gltf.bufferViews[image.bufferView].byteLength]
        elif image.uri and image.uri.startswith("data:"):
            raw = base64.b64decode(image.uri.split(",", 1)[1])
        elif image.uri:
            raw = (self.path.parent / image.uri).read_bytes()
        else:
            self.fail(f"image {index} has no data")
        try:
            return np.asarray(Image.open(io.BytesIO(raw)).convert("RGBA"))
        except Exception as error:
            self.fail(f"image {index} cannot be decoded: {error}")


# -- writing ------------------------------------------------------------------
