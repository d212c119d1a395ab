"""Result files are written with the umask's mode (0644 under 022), folders 0755: others can read them."""

from __future__ import annotations

import os
import stat

import numpy as np
import pytest

from swashplate import io


@pytest.fixture(params=[0o022, 0o027, 0o002])
def umask(request):
    old = os.umask(request.param)
    try:
        yield request.param
    finally:
        os.umask(old)


def _mode(path) -> int:
    return stat.S_IMODE(os.stat(path).st_mode)


def test_current_umask_reads_without_changing(umask):
    assert io.current_umask() == umask
    assert io.current_umask() == umask


def test_writers_honour_umask(tmp_path, umask):
    io.write_json(tmp_path / "a.json", {"x": 1.0})
    io.write_csv(tmp_path / "a.csv", {"t": np.arange(3.0)})
    io.write_mat(tmp_path / "a.mat", {"t": np.arange(3.0)})
    with io.atomic_write(tmp_path / "sub" / "b.bin", "wb") as fh:
        fh.write(b"1")
    for name in ("a.json", "a.csv", "a.mat", "sub/b.bin"):
        assert _mode(tmp_path / name) == 0o666 & ~umask, name
    assert _mode(tmp_path / "sub") == 0o777 & ~umask


def test_default_umask_gives_0644_files_0755_folders(tmp_path):
    old = os.umask(0o022)
    try:
        io.write_json(tmp_path / "a.json", {})
        d = io.make_temp_dir(tmp_path, ".out.")
    finally:
        os.umask(old)
    assert _mode(tmp_path / "a.json") == 0o644
    assert _mode(d) == 0o755


def test_figure_writer_honours_umask(tmp_path, umask):
    import matplotlib.pyplot as plt

    from swashplate.report.piezo_figures import save_figure

    fig, _ = plt.subplots()
    save_figure(fig, tmp_path / "f.png")
    assert _mode(tmp_path / "f.png") == 0o666 & ~umask
