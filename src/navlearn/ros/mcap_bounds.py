"""What an MCAP file's chunks unpack to, measured before the `rosbags` reader unpacks them: it
unpacks each chunk whole, whatever size the chunk declares (a crafted 66 KB bag took 4.4 GB).

The file is walked record by record (MCAP: an 8-byte magic, then records of a 1-byte opcode, an
8-byte little-endian length and their content); each chunk's content (message times, declared
unpacked size, CRC, compression, compressed records) is unpacked here with a cap on the output, so
no chunk costs more than the cap in memory. Chunks without compression are bounded by the file.
"""

from __future__ import annotations

from pathlib import Path

from navlearn import inputs
from navlearn.errors import InputError

MAGIC = b"\x89MCAP0\r\n"
CHUNK, FOOTER = 0x06, 0x02
MAX_CHUNK_BYTES = 256 << 20
"""Most bytes one chunk may unpack to [bytes] (navlearn's episode bags write chunks of ~1 MB)."""


def check_chunks(path: Path, limit: int | None = None) -> None:
    """InputError naming `path` if a chunk of the MCAP file unpacks, or says it unpacks, to more
    than `limit` bytes (default MAX_CHUNK_BYTES). A file that is not MCAP, or one cut short, is
    left to the reader."""
    limit = MAX_CHUNK_BYTES if limit is None else limit
    with inputs.open_regular(path) as fh:
        if fh.read(len(MAGIC)) != MAGIC:
            return
        while len(head := fh.read(9)) == 9:
            opcode, length = head[0], int.from_bytes(head[1:], "little")
            if opcode != CHUNK:
                if opcode == FOOTER:
                    return
                fh.seek(length, 1)
                continue
            body = fh.read(length)
            declared = int.from_bytes(body[16:24], "little")
            n = int.from_bytes(body[28:32], "little")
            compression = body[32 : 32 + n].decode("utf-8", "replace")
            size = int.from_bytes(body[32 + n : 40 + n], "little")
            packed = body[40 + n : 40 + n + size]
            if declared > limit or _unpacked(compression, packed, limit) > limit:
                raise InputError(f"{path}: a chunk unpacks to over {limit >> 20} MiB (a crafted bag?); not read")


def _unpacked(compression: str, data: bytes, limit: int) -> int:
    """Bytes `data` unpacks to, counted up to `limit` + 1 (0 for a compression not known here:
    the reader refuses it)."""
    if compression == "":
        return len(data)
    if compression == "zstd":
        try:
            from compression import zstd
        except ImportError:
            from backports import zstd
        total = 0
        while data and total <= limit:  # frame by frame
            decompressor = zstd.ZstdDecompressor()
            try:
                total += len(decompressor.decompress(data, max_length=limit + 1 - total))
            except zstd.ZstdError:
                return 0  # damaged: the reader says so
            if not decompressor.eof:
                return total if total > limit else 0
            data = decompressor.unused_data
        return total
    if compression == "lz4":
        import lz4.frame

        try:
            return len(lz4.frame.LZ4FrameDecompressor().decompress(data, max_length=limit + 1))
        except RuntimeError:
            return 0
    return 0
