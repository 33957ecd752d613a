import os
import stat

import pytest

from warehouse.atomic import atomic_write, atomic_write_json, atomic_write_text


def test_a_failed_write_keeps_the_old_file_and_leaves_no_temp(tmp_path):
    target = tmp_path / "out.json"
    atomic_write_text(target, "old")

    def explode(fh):
        fh.write(b"partial")
        raise RuntimeError("disk full")

    with pytest.raises(RuntimeError):
        atomic_write(target, explode)
    assert target.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.json"]


def test_json_is_sorted_and_newline_terminated_and_folders_are_created(tmp_path):
    target = tmp_path / "a" / "b" / "summary.json"
    with pytest.raises(FileNotFoundError):
        atomic_write_json(target, {"b": 1})
    atomic_write_json(target, {"b": 1, "a": [1, 2]}, make_parents=True)
    text = target.read_text()
    assert text.endswith("\n") and text.index('"a"') < text.index('"b"')


def test_a_new_file_gets_the_umask_mode_and_a_rewrite_keeps_the_files_mode(tmp_path):
    # The temp file behind each write is made 0600; the result must not be.
    old = os.umask(0o022)
    try:
        fresh = tmp_path / "fresh.txt"
        atomic_write_text(fresh, "a")
        assert stat.S_IMODE(fresh.stat().st_mode) == 0o644
        os.umask(0o077)
        shared = tmp_path / "shared.txt"
        shared.write_text("old")
        shared.chmod(0o664)
        atomic_write_text(shared, "new")
        assert stat.S_IMODE(shared.stat().st_mode) == 0o664 and shared.read_text() == "new"
    finally:
        os.umask(old)


def test_a_folder_that_cannot_hold_the_file_names_the_file_not_the_temp(tmp_path):
    # render -o afile/x.png reported the hidden temp file's name
    (tmp_path / "afile").write_text("")
    target = tmp_path / "afile" / "x.png"
    with pytest.raises(NotADirectoryError) as err:
        atomic_write_text(target, "x")
    assert err.value.filename == str(target)
