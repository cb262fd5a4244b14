"""The one read of a raw file that an ingest makes (validate.io.raw_bytes): every read of the
path within a snapshot is served from its bytes, others are not, and a read after the bytes
were released goes to the disk and is marked so that the ingest hashes the file again."""

from __future__ import annotations

import hashlib

from validate.io import raw_bytes


def test_reads_within_a_snapshot_are_its_bytes_whatever_the_disk_holds(tmp_path):
    path, other = tmp_path / "raw.csv", tmp_path / "other.csv"
    path.write_bytes(b"t;a\n0;1\n")
    other.write_bytes(b"x\n")
    with raw_bytes.snapshot(path) as snap:
        path.write_bytes(b"changed on disk\n")
        assert raw_bytes.read_whole(path) == b"t;a\n0;1\n"
        assert raw_bytes.size(path) == 8
        with raw_bytes.open_binary(path) as fh:
            assert fh.readline() == b"t;a\n"
        with raw_bytes.open_text(path, encoding="latin-1") as fh:
            assert fh.read() == "t;a\n0;1\n"
        assert raw_bytes.source(path).read() == b"t;a\n0;1\n"
        assert raw_bytes.read_whole(other) == b"x\n"  # another file: read as it is
        assert snap.sha256() == hashlib.sha256(b"t;a\n0;1\n").hexdigest()
        assert not snap.otherwise
    assert raw_bytes.read_whole(path) == b"changed on disk\n"  # outside: the disk


def test_a_read_after_release_or_by_a_library_is_marked(tmp_path):
    path = tmp_path / "raw.csv"
    path.write_bytes(b"abc\n")
    with raw_bytes.snapshot(path) as snap:
        raw_bytes.release(path)
        assert snap.data is None
        assert not snap.otherwise
        assert raw_bytes.read_whole(path) == b"abc\n"  # from the disk now
        assert snap.otherwise
        assert snap.sha256() == hashlib.sha256(b"abc\n").hexdigest()  # hashed before release
    with raw_bytes.snapshot(path) as snap:
        raw_bytes.read_otherwise(tmp_path / "." / "raw.csv")  # the same file by another name
        assert snap.otherwise
