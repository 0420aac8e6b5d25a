"""granflow.atomic: the one temp-file-then-rename writer every output goes through."""
import pytest

from granflow.atomic import atomic_write, write_text


def test_failed_write_leaves_neither_target_nor_temp(tmp_path):
    target = tmp_path / "out.txt"

    def boom(tmp):
        tmp.write_text("partial")
        raise RuntimeError("disk on fire")

    with pytest.raises(RuntimeError):
        atomic_write(target, boom)
    assert list(tmp_path.iterdir()) == []


def test_failed_rewrite_keeps_the_old_file(tmp_path):
    target = write_text(tmp_path / "out.txt", "old")
    with pytest.raises(RuntimeError):
        atomic_write(target, lambda tmp: (tmp.write_text("new half"), (_ for _ in ()).throw(RuntimeError())))
    assert target.read_text() == "old" and len(list(tmp_path.iterdir())) == 1
    write_text(target, "new")
    assert target.read_text() == "new"
