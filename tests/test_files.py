"""Saving: files follow the user's umask like open() does, and a folder written as a unit replaces the old one
whole or not at all."""

import os
import stat

import pytest

from armlab.files import write_bytes_atomic, write_folder_atomic, write_json_atomic


@pytest.fixture
def restore_umask():
    """Put the process umask back after a test that sets it."""
    previous = os.umask(0o022)
    yield
    os.umask(previous)


def mode(path):
    return stat.S_IMODE(os.stat(path).st_mode)


@pytest.mark.parametrize(("mask", "file_mode", "folder_mode"), [(0o022, 0o644, 0o755), (0o077, 0o600, 0o700),
                                                                  (0o002, 0o664, 0o775)])
def test_saved_files_and_folders_follow_the_umask(tmp_path, restore_umask, mask, file_mode, folder_mode):
    os.umask(mask)
    write_json_atomic(tmp_path / "doc.json", {"a": 1})
    write_bytes_atomic(tmp_path / "new" / "data.bin", b"xyz")
    with write_folder_atomic(tmp_path / "unit") as staging:
        write_bytes_atomic(staging / "inside.bin", b"1")
    assert mode(tmp_path / "doc.json") == file_mode and mode(tmp_path / "new" / "data.bin") == file_mode
    assert mode(tmp_path / "unit" / "inside.bin") == file_mode
    assert mode(tmp_path / "unit") == folder_mode and mode(tmp_path / "new") == folder_mode


def test_a_folder_replaces_the_old_one_whole_and_leaves_nothing_beside_it(tmp_path):
    target = tmp_path / "unit"
    with write_folder_atomic(target) as staging:
        (staging / "old-only.txt").write_text("old")
        (staging / "both.txt").write_text("old")
    with write_folder_atomic(target) as staging:
        assert staging.parent == tmp_path and staging.name.startswith(".unit.")
        (staging / "both.txt").write_text("new")
    assert {p.name: p.read_text() for p in target.iterdir()} == {"both.txt": "new"}
    assert [p.name for p in tmp_path.iterdir()] == ["unit"]


def test_a_failure_inside_leaves_the_old_folder_as_it_was(tmp_path):
    target = tmp_path / "unit"
    target.mkdir()
    (target / "kept.txt").write_text("old")
    with pytest.raises(RuntimeError, match="half-way"), write_folder_atomic(target) as staging:
        (staging / "kept.txt").write_text("new")
        raise RuntimeError("half-way")
    assert [p.name for p in tmp_path.iterdir()] == ["unit"]
    assert (target / "kept.txt").read_text() == "old"


def test_only_into_empty_fills_an_empty_folder_and_refuses_a_full_one(tmp_path):
    empty, full = tmp_path / "empty", tmp_path / "full"
    empty.mkdir()
    full.mkdir()
    (full / "mine.txt").write_text("mine")
    with write_folder_atomic(empty, only_into_empty=True) as staging:
        (staging / "made.txt").write_text("made")
    assert [p.name for p in empty.iterdir()] == ["made.txt"]
    with pytest.raises(OSError), write_folder_atomic(full, only_into_empty=True) as staging:
        (staging / "made.txt").write_text("made")
    assert [p.name for p in full.iterdir()] == ["mine.txt"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["empty", "full"]
