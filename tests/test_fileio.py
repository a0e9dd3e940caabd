"""Safe file output: atomic replacement, the resumable ``.partial`` of a sweep, no output over an input."""

import os
import stat

import pytest

from eyecontrol.errors import InvalidInput
from eyecontrol.fileio import PartialCsv, atomic_write, check_output_path


def test_failed_write_leaves_the_old_file_and_no_temporary(tmp_path):
    target = tmp_path / "out.csv"
    target.write_text("old\n")
    os.chmod(target, 0o640)
    with pytest.raises(KeyboardInterrupt):
        with atomic_write(str(target)) as handle:
            handle.write("half of the new")
            raise KeyboardInterrupt
    assert target.read_text() == "old\n" and os.listdir(tmp_path) == ["out.csv"]
    with atomic_write(str(target)) as handle:
        handle.write("new\n")
    assert target.read_text() == "new\n" and os.listdir(tmp_path) == ["out.csv"]
    assert stat.S_IMODE(os.stat(target).st_mode) == 0o640  # the target's permissions are kept


def test_write_through_a_symlink_keeps_the_link(tmp_path):
    real, link = tmp_path / "real.txt", tmp_path / "link.txt"
    real.write_text("old\n")
    os.symlink(real, link)
    with atomic_write(str(link)) as handle:
        handle.write("new\n")
    assert link.is_symlink() and real.read_text() == "new\n"


def test_check_output_path(tmp_path):
    src = tmp_path / "in.csv"
    src.write_text("x\n")
    check_output_path(str(tmp_path / "new.csv"), "--output", {"--input": str(src)})
    with pytest.raises(InvalidInput, match="it is a folder"):
        check_output_path(str(tmp_path), "--csv")
    with pytest.raises(InvalidInput, match="does not exist"):
        check_output_path(str(tmp_path / "no" / "x.csv"), "--csv")
    with pytest.raises(InvalidInput, match="same file as --input"):
        check_output_path(str(tmp_path / "." / "in.csv"), "--output", {"--input": str(src)})


HEADER = ["case", "value"]


def test_partial_resumes_and_commits_in_order(tmp_path):
    path = str(tmp_path / "sweep.csv")
    with PartialCsv(path, HEADER, ["case"], {"n": 1}) as sweep:
        assert sweep.resume() == {}
        sweep.add([2.0, 0.5])
    assert os.listdir(tmp_path) == ["sweep.csv.partial"]  # interrupted: only the .partial
    with open(path + ".partial", "a") as handle:
        handle.write("3.0,0.")  # a row torn by the interrupt
    sweep = PartialCsv(path, HEADER, ["case"], {"n": 1})
    done = sweep.resume()
    assert list(done) == [PartialCsv.key([2.0])]
    sweep.add([1.0, 0.25])
    sweep.add([3.0, 0.75])
    sweep.commit([PartialCsv.key([a]) for a in (1.0, 2.0, 3.0)])
    assert os.listdir(tmp_path) == ["sweep.csv"]
    assert (tmp_path / "sweep.csv").read_text().splitlines() == ["case,value", "1.0,0.25", "2.0,0.5", "3.0,0.75"]


def test_partial_from_other_settings_is_refused(tmp_path):
    path = str(tmp_path / "sweep.csv")
    with PartialCsv(path, HEADER, ["case"], {"n": 1}) as sweep:
        sweep.resume()
        sweep.add([1.0, 0.5])
    with pytest.raises(InvalidInput, match=r"other settings \(n = 1 there, 2 now\)"):
        PartialCsv(path, HEADER, ["case"], {"n": 2}).resume()
    with pytest.raises(InvalidInput, match="the header differs"):
        PartialCsv(path, ["case", "other"], ["case"], {"n": 1}).resume()
    (tmp_path / "sweep.csv.partial").write_text("case,value\n1.0,0.5\n")
    with pytest.raises(InvalidInput, match="not a partial sweep written by eyecontrol"):
        PartialCsv(path, HEADER, ["case"], {"n": 1}).resume()


def test_plot_is_saved_atomically_in_the_format_of_its_final_name(tmp_path, monkeypatch):
    from matplotlib.figure import Figure

    from eyecontrol.plots._save import save_figure

    fig = Figure()
    fig.subplots().plot([0, 1], [1, 0])
    save_figure(fig, str(tmp_path / "f.pdf"), dpi=50)
    assert (tmp_path / "f.pdf").read_bytes()[:5] == b"%PDF-" and os.listdir(tmp_path) == ["f.pdf"]

    def full_disk(self, fname, **kwargs):
        with open(fname, "wb") as handle:
            handle.write(b"\x89PNG half an image")
        raise OSError(28, "No space left on device")
    monkeypatch.setattr(Figure, "savefig", full_disk)
    with pytest.raises(OSError):
        save_figure(fig, str(tmp_path / "g.png"), dpi=50)
    assert os.listdir(tmp_path) == ["f.pdf"]
    with pytest.raises(InvalidInput, match="unknown image format 'xyz'"):
        save_figure(fig, str(tmp_path / "h.xyz"), dpi=50)
