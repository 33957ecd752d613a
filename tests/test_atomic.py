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
