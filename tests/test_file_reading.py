"""Reading files: a file over its limit is refused from its size alone, and JSON numbers are finite."""

import os
import subprocess
from pathlib import Path

import pytest

from armlab.errors import BadFileError
from armlab.file_reading import MB, parse_json, read_json, read_limited


def bytes_read_so_far() -> int:
    """Bytes this process has read through system calls (Linux /proc/self/io)."""
    for line in Path("/proc/self/io").read_text().splitlines():
        if line.startswith("rchar:"):
            return int(line.split()[1])
    raise AssertionError("no rchar in /proc/self/io")


def sparse_file(path: Path, size: str) -> Path:
    """A file of ``size`` (as truncate(1) takes it) that occupies no disk space and takes no time to make."""
    path.write_text('{"waypoints": [')
    subprocess.run(["truncate", "-s", size, str(path)], check=True)
    return path


def test_a_file_over_its_limit_is_refused_without_being_read(tmp_path):
    path = sparse_file(tmp_path / "big.json", "100M")
    before = bytes_read_so_far()
    with pytest.raises(BadFileError) as error:
        read_json(path, 10 * MB, "waypoint file")
    assert bytes_read_so_far() - before < MB
    message = str(error.value)
    assert str(path) in message and "100 MB" in message and "10 MB a waypoint file" in message
    assert "\n" not in message and path.stat().st_size == 100 * MB


def test_a_file_within_its_limit_is_read_whole_and_a_device_without_a_size_is_cut_at_the_limit(tmp_path):
    path = tmp_path / "small.json"
    path.write_bytes(b"[1, 2.5]")
    assert read_json(path, 8, "list") == [1, 2.5]
    with pytest.raises(BadFileError, match="more than the"):
        read_limited("/dev/zero", 1000, "stream")


def test_reading_relative_to_an_open_folder_names_the_whole_path(tmp_path):
    (tmp_path / "a.json").write_text('{"x": 1}')
    fd = os.open(tmp_path, os.O_RDONLY | os.O_DIRECTORY)
    try:
        assert read_json(tmp_path / "a.json", MB, "file", dir_fd=fd) == {"x": 1}
        with pytest.raises(BadFileError, match=str(tmp_path / "a.json")):
            read_json(tmp_path / "a.json", 3, "file", dir_fd=fd)
    finally:
        os.close(fd)


@pytest.mark.parametrize("text", ["[NaN]", '{"a": Infinity}', "-Infinity", "[1e999]", "-1e400", "[" * 100000])
def test_non_finite_numbers_and_absurd_nesting_are_malformed(text):
    with pytest.raises(ValueError):
        parse_json(text.encode())


def test_parsing_keeps_ints_and_floats_apart():
    assert parse_json(b'{"i": 3, "f": 3.0, "b": true}') == {"i": 3, "f": 3.0, "b": True}
    assert isinstance(parse_json(b"3"), int) and isinstance(parse_json(b"3.0"), float)
