"""The recordings reader (format granular-wsl-ldv/1): checksums, the files it reads, and a
refusal naming file, line or column and the fix for every way a folder can be wrong."""
from __future__ import annotations

from pathlib import Path
from typing import Callable

import numpy as np
import pandas as pd
import pytest

from granular_wsl.pipeline import recordings as rec_io
from granular_wsl.studies import experiment as ex

FS = 1.0e5
N = 400


def _write(folder: Path, n_particles: int = 3) -> Path:
    t = np.arange(N) / FS
    v = np.sin(2 * np.pi * 1.2e4 * t)[:, None] * np.arange(1, n_particles + 1) * 1e-4
    recs = ex.acquire_chain(t, v, ex.LDVSettings(sampling_rate_hz=FS, noise_mode="none"))
    rec_io.write_recordings(folder, recs)
    return folder


def _edit_manifest(folder: Path, row: int, col: str, value: str, drop_sha: bool = True) -> None:
    man = pd.read_csv(folder / "manifest.csv", dtype=str, keep_default_na=False)
    man.loc[row, col] = value
    if drop_sha:
        man = man.drop(columns="sha256")
    man.to_csv(folder / "manifest.csv", index=False)


def _edit_lines(folder: Path, name: str, edit: Callable[[list[str]], list[str]]) -> None:
    p = folder / name
    p.write_text("\n".join(edit(p.read_text().splitlines())) + "\n")


def _data_line(lines: list[str], k: int) -> int:
    """Index in ``lines`` of the k-th sample row (0-based) below the header."""
    header = next(i for i, line in enumerate(lines) if line.startswith("t_s,"))
    return header + 1 + k


def test_writer_fills_sha256_and_reader_names_every_file(tmp_path: Path) -> None:
    folder = _write(tmp_path / "rec")
    man = pd.read_csv(folder / "manifest.csv")
    assert list(man.columns) == list(rec_io.MANIFEST_COLUMNS)
    for row in man.itertuples():
        assert row.sha256 == rec_io.file_sha256(folder / row.file)
    files = rec_io.recording_files(folder)
    assert files == [folder / "manifest.csv"] + [folder / f"particle_{p:02d}.csv" for p in (1, 2, 3)]
    prov = rec_io.recordings_provenance(folder)
    assert sorted(prov) == ["manifest.csv", "particle_01.csv", "particle_02.csv", "particle_03.csv"]
    assert prov["particle_02.csv"] == man.loc[1, "sha256"]
    d0 = rec_io.recordings_digest(prov)
    _edit_lines(folder, "particle_02.csv", lambda ls: ls[:-1] + [ls[-1].split(",")[0] + ",0.0"])
    assert rec_io.recordings_digest(rec_io.recordings_provenance(folder)) != d0


def test_edited_file_fails_its_checksum(tmp_path: Path) -> None:
    folder = _write(tmp_path / "rec")
    _edit_lines(folder, "particle_02.csv",
                lambda ls: [(line.split(",")[0] + ",0.0") if line[:1].isdigit() else line for line in ls])
    with pytest.raises(rec_io.RecordingError, match=r"particle_02\.csv: sha256 .* \(row 2\).*Fix: restore the file"):
        rec_io.read_recordings(folder)


def _refusal(folder: Path) -> str:
    with pytest.raises(rec_io.RecordingError) as err:
        rec_io.read_recordings(folder)
    msg = str(err.value)
    assert "Fix:" in msg, msg
    return msg


def test_empty_file(tmp_path: Path) -> None:
    folder = _write(tmp_path / "rec")
    _edit_manifest(folder, 0, "n_samples", "")  # (the sha256 would catch it first)
    (folder / "particle_01.csv").write_text("")
    msg = _refusal(folder)
    assert "particle_01.csv: empty file" in msg


def test_empty_manifest(tmp_path: Path) -> None:
    folder = _write(tmp_path / "rec")
    (folder / "manifest.csv").write_text("")
    assert "manifest.csv: empty file" in _refusal(folder)


def test_non_numeric_velocity_names_line_and_column(tmp_path: Path) -> None:
    folder = _write(tmp_path / "rec")
    _edit_manifest(folder, 1, "source", "synthetic")
    lines = (folder / "particle_02.csv").read_text().splitlines()
    k = _data_line(lines, 17)
    lines[k] = lines[k].split(",")[0] + ",1.2e-3 mm/s"
    (folder / "particle_02.csv").write_text("\n".join(lines) + "\n")
    msg = _refusal(folder)
    assert f"particle_02.csv: line {k + 1}, column v_beam: '1.2e-3 mm/s' is not a number" in msg


@pytest.mark.parametrize("value", ["0", "-5", "fast", ""])
def test_bad_sampling_rate_names_row_and_column(tmp_path: Path, value: str) -> None:
    folder = _write(tmp_path / "rec")
    _edit_manifest(folder, 2, "sampling_rate_hz", value)
    msg = _refusal(folder)
    assert "manifest.csv: row 3, column sampling_rate_hz" in msg and "ZeroDivision" not in msg


def test_non_numeric_trigger_delay(tmp_path: Path) -> None:
    folder = _write(tmp_path / "rec")
    _edit_manifest(folder, 0, "trigger_delay_s", "unknown")
    msg = _refusal(folder)
    assert "row 1, column trigger_delay_s: 'unknown' is not a number" in msg


@pytest.mark.parametrize("bad", ["nan", "inf", "-inf"])
def test_single_non_finite_sample_is_located(tmp_path: Path, bad: str) -> None:
    folder = _write(tmp_path / "rec")
    _edit_manifest(folder, 0, "source", "synthetic")
    lines = (folder / "particle_03.csv").read_text().splitlines()
    k = _data_line(lines, 200)
    lines[k] = lines[k].split(",")[0] + "," + bad
    (folder / "particle_03.csv").write_text("\n".join(lines) + "\n")
    msg = _refusal(folder)
    assert f"particle_03.csv: line {k + 1}, column v_beam: '{bad}' is not finite (1 such sample" in msg
    assert "at least two" not in msg


def test_swapped_rows_are_named_as_out_of_order(tmp_path: Path) -> None:
    folder = _write(tmp_path / "rec")
    _edit_manifest(folder, 0, "source", "synthetic")
    lines = (folder / "particle_01.csv").read_text().splitlines()
    k = _data_line(lines, 50)
    lines[k], lines[k + 1] = lines[k + 1], lines[k]
    (folder / "particle_01.csv").write_text("\n".join(lines) + "\n")
    msg = _refusal(folder)
    assert f"particle_01.csv: line {k + 2}" in msg and "time order" in msg and "sort the rows by t_s" in msg


def test_fractional_particle_is_refused(tmp_path: Path) -> None:
    folder = _write(tmp_path / "rec")
    _edit_manifest(folder, 2, "particle", "5.7")
    msg = _refusal(folder)
    assert "row 3, column particle: '5.7' is not a whole number" in msg


def test_shifted_time_axis_is_refused(tmp_path: Path) -> None:
    folder = _write(tmp_path / "rec")
    _edit_manifest(folder, 0, "source", "synthetic")

    def shift(lines: list[str]) -> list[str]:
        out = []
        for line in lines:
            if line[:1].isdigit():
                t, v = line.split(",")
                line = f"{float(t) + 0.010:.10e},{v}"
            out.append(line)
        return out

    _edit_lines(folder, "particle_02.csv", shift)
    msg = _refusal(folder)
    assert "particle_02.csv: time axis starts at t_s = 0.01" in msg and "same trigger" in msg


def test_short_channel_is_refused_not_truncated(tmp_path: Path) -> None:
    folder = _write(tmp_path / "rec")
    _edit_manifest(folder, 2, "n_samples", "")
    _edit_lines(folder, "particle_03.csv", lambda ls: ls[:-100])
    msg = _refusal(folder)
    assert f"particle_03.csv: {N - 100} samples, particle_01.csv has {N}" in msg
    # the measurement model refuses too (it used to cut every record to the shortest)
    recs = rec_io.read_recordings(_write(tmp_path / "ok"))
    short = ex.Recording(3, recs[2].t_s[:-100], recs[2].v_beam_m_per_s[:-100], 45.0, FS)
    with pytest.raises(ValueError, match="not cut to the shortest"):
        ex.assemble([recs[0], recs[1], short])
    shifted = ex.Recording(3, recs[2].t_s + 0.01, recs[2].v_beam_m_per_s, 45.0, FS)
    with pytest.raises(ValueError, match="do not share one time axis"):
        ex.assemble([recs[0], recs[1], shifted])


def test_missing_file_and_missing_manifest(tmp_path: Path) -> None:
    folder = _write(tmp_path / "rec")
    (folder / "particle_02.csv").unlink()
    assert "particle_02.csv: no such file" in _refusal(folder)
    with pytest.raises(rec_io.RecordingError, match="no LDV manifest"):
        rec_io.read_recordings(tmp_path / "nowhere")
