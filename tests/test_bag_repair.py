"""tde-bag-repair touches only the bag it is given (issue 17, item 8): a lone .mcap among a user's
files is read, not moved; a cut with nothing to recover changes nothing; a write that fails (a
full disk) leaves the original as it was."""

import errno
import os

import pytest

from synthetic_bags import write_known_bag
from tde_analysis import bag_repair
from tde_analysis.bag import open_bag


def _cut(tmp_path, folder, fraction=0.6):
    """A bag folder as a killed recorder leaves it: the .mcap cut short, no metadata.yaml."""
    write_known_bag(tmp_path / "full", duration=5.0)
    data = next((tmp_path / "full").glob("*.mcap")).read_bytes()
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "run.mcap").write_bytes(data[: int(len(data) * fraction)])
    return folder / "run.mcap"


def _listing(root):
    return sorted((str(p.relative_to(root)), p.stat().st_size if p.is_file() else None) for p in root.rglob("*"))


def test_a_lone_mcap_among_other_files_is_read_not_moved(tmp_path, capsys):
    downloads = tmp_path / "Downloads"
    mcap = _cut(tmp_path, downloads)
    (downloads / "notes.txt").write_text("mine")
    before = mcap.read_bytes()
    assert bag_repair.main([str(mcap)]) == 0
    assert (downloads / "notes.txt").read_text() == "mine" and not (tmp_path / "Downloads.cut").exists()
    assert mcap.read_bytes() == before  # the original, untouched
    repaired = open_bag(downloads / "run")  # a new bag folder beside it
    assert not repaired.partial and len(repaired.messages["/joint_states"]) > 0
    assert f"original left as it was: {mcap}" in capsys.readouterr().out


def test_a_bag_folder_is_repaired_in_place_and_kept_as_cut(tmp_path):
    mcap = _cut(tmp_path, tmp_path / "bag")
    assert bag_repair.main([str(tmp_path / "bag")]) == 0
    assert not open_bag(tmp_path / "bag").partial and (tmp_path / "bag.cut" / mcap.name).is_file()


def test_a_cut_with_nothing_to_recover_is_an_error_that_changes_nothing(tmp_path, capsys):
    _cut(tmp_path, tmp_path / "bag", fraction=0.001)
    before = _listing(tmp_path)
    assert bag_repair.main([str(tmp_path / "bag")]) == 2
    assert "no message is recoverable" in capsys.readouterr().err
    assert _listing(tmp_path) == before


def test_a_full_disk_leaves_the_original_as_it_was(tmp_path, monkeypatch, capsys):
    _cut(tmp_path, tmp_path / "bag")
    before = _listing(tmp_path)

    def full_disk(path, records, registered=()):
        path.mkdir()
        (path / "partial.mcap").write_bytes(b"x" * 100)
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(bag_repair, "write_bag", full_disk)
    assert bag_repair.main([str(tmp_path / "bag")]) == 1
    err = capsys.readouterr().err
    assert "cannot write the repaired bag" in err and "No space left on device" in err and "nothing was changed" in err
    assert _listing(tmp_path) == before  # no half-written bag left either


@pytest.mark.parametrize("taken", ["bag.cut"])
def test_a_taken_name_is_an_error_that_changes_nothing(tmp_path, taken):
    _cut(tmp_path, tmp_path / "bag")
    (tmp_path / taken).mkdir()
    before = _listing(tmp_path)
    assert bag_repair.main([str(tmp_path / "bag")]) == 2
    assert _listing(tmp_path) == before
