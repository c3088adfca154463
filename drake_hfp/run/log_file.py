"""log.npz: a ``.npz`` archive (what ``np.load`` reads) with LZMA members compressed for speed.

:func:`write_npz` writes the members as ``np.savez_compressed`` lays them out
(``<key>.npy`` in a ZIP archive), compressed with LZMA (ZIP method 14, the
stream as Python's ``zipfile`` writes it: raw LZMA1 with an end marker, behind
its 4-byte version and properties header), so ``np.load`` and ``zipfile`` read
it as any ``.npz``. ``zipfile`` offers no choice of LZMA settings (it always
uses preset 6), so this module writes the small ZIP container itself with
``zipfile``'s own header records; the settings are those of
:data:`LZMA_FILTER`:

* fast mode with a 4 KiB dictionary and the shortest matches searched once
  (hash chain of 3-byte prefixes, nice length 5, depth 1): the signals change
  sample by sample, so long-range matches are rare and the range coder does
  the work; it compresses the 72 s parabola's log (26.7 MB of float32 arrays)
  to 11.1 MB in ≈ 1.5 s of CPU, against 10.6 MB in 7.1 s with preset 6 and
  15.9 MB in 0.5 s with deflate at level 1 (measured on the machine of
  benchmarks/README.md);
* lc = 0, lp = 2, pb = 2: literals and matches aligned on the 4-byte floats.

The members are compressed by a small pool of threads (LZMA releases the GIL),
and written in the order given. Every member has the same fixed timestamp, so
the same arrays give the same bytes.
"""

import concurrent.futures
import io
import lzma
import os
import pathlib
import struct
import zipfile
import zlib

import numpy as np

__all__ = ["LZMA_FILTER", "default_workers", "write_npz"]

#: The LZMA1 settings of log.npz's members (see the module doc).
LZMA_FILTER = {
    "id": lzma.FILTER_LZMA1,
    "mode": lzma.MODE_FAST,
    "mf": lzma.MF_HC3,
    "nice_len": 5,
    "depth": 1,
    "dict_size": 1 << 12,
    "lc": 0,
    "lp": 2,
    "pb": 2,
}

_DATE_TIME = (1980, 1, 1, 0, 0, 0)
_EOS_MARKER_FLAG = 0x02  # ZIP general purpose bit 1 for LZMA: the stream ends with an end marker
_ZIP32_LIMIT = (1 << 32) - 1


def _lzma_properties() -> bytes:
    """The 5-byte LZMA1 properties of :data:`LZMA_FILTER`: (pb · 5 + lp) · 9 + lc, then the dictionary size."""
    f = LZMA_FILTER
    return struct.pack("<BI", (f["pb"] * 5 + f["lp"]) * 9 + f["lc"], f["dict_size"])


def _lzma_member(raw: bytes) -> bytes:
    """ZIP method 14 data: LZMA SDK version 9.04 (as zipfile writes), the properties' size and them, the stream."""
    properties = _lzma_properties()
    stream = lzma.compress(raw, format=lzma.FORMAT_RAW, filters=[LZMA_FILTER])
    return struct.pack("<BBH", 9, 4, len(properties)) + properties + stream


def _npy_bytes(array: np.ndarray) -> bytes:
    buffer = io.BytesIO()
    np.lib.format.write_array(buffer, array, allow_pickle=False)
    return buffer.getvalue()


def _compressed_members(arrays: dict, workers: int):
    """(name, raw .npy bytes, ZIP method 14 data) of each array, in order; compressed ``workers`` at a time."""

    def compress(item):
        key, array = item
        raw = _npy_bytes(np.asanyarray(array))
        return key, raw, _lzma_member(raw)

    if workers <= 1:
        yield from map(compress, arrays.items())
        return
    with concurrent.futures.ThreadPoolExecutor(max_workers=workers) as pool:
        yield from pool.map(compress, arrays.items())


def default_workers() -> int:
    """Threads compressing log.npz: the CPUs this process may use, at most 2."""
    try:
        cpus = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        cpus = os.cpu_count() or 1
    return max(1, min(2, cpus))


def write_npz(path: pathlib.Path, arrays: dict, workers: int | None = None) -> None:
    """Writes ``arrays`` (name -> array) to ``path`` as an LZMA ``.npz``; ``np.load(path)`` reads them back.

    Args:
        path: the file to write.
        arrays: the members, written in this order.
        workers: threads compressing the members (default :func:`default_workers`); the bytes are the same
            for any number.

    Raises:
        ValueError: a member of 4 GiB or more (this writer has no ZIP64 records).
    """
    infos = []
    with open(path, "wb") as out:
        for key, raw, data in _compressed_members(arrays, default_workers() if workers is None else workers):
            if max(len(raw), len(data), out.tell()) >= _ZIP32_LIMIT:
                raise ValueError(f"log member {key!r} is too large for a ZIP archive without ZIP64 records")
            info = zipfile.ZipInfo(f"{key}.npy", date_time=_DATE_TIME)
            info.compress_type = zipfile.ZIP_LZMA
            info.flag_bits |= _EOS_MARKER_FLAG
            info.CRC, info.file_size, info.compress_size = zlib.crc32(raw), len(raw), len(data)
            info.header_offset = out.tell()
            out.write(info.FileHeader(zip64=False))
            out.write(data)
            infos.append(info)
        start = out.tell()
        for info in infos:
            out.write(_central_directory_record(info))
        size = out.tell() - start
        out.write(
            struct.pack(
                zipfile.structEndArchive, zipfile.stringEndArchive, 0, 0, len(infos), len(infos), size, start, 0
            )
        )


def _central_directory_record(info: zipfile.ZipInfo) -> bytes:
    """The central directory entry of a member written by :func:`write_npz` (as ``zipfile`` writes one)."""
    dt = info.date_time
    dosdate = (dt[0] - 1980) << 9 | dt[1] << 5 | dt[2]
    dostime = dt[3] << 11 | dt[4] << 5 | (dt[5] // 2)
    name = info.filename.encode("ascii")
    return (
        struct.pack(
            zipfile.structCentralDir,
            zipfile.stringCentralDir,
            info.create_version,
            info.create_system,
            info.extract_version,
            info.reserved,
            info.flag_bits,
            info.compress_type,
            dostime,
            dosdate,
            info.CRC,
            info.compress_size,
            info.file_size,
            len(name),
            0,
            0,
            0,
            info.internal_attr,
            info.external_attr,
            info.header_offset,
        )
        + name
    )
