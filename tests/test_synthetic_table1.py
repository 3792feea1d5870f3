"""vfts-table1 (estimator.cli.table1) end to end at a tiny size: generate, train both models, evaluate."""

from __future__ import annotations

import json
import sys

import pytest

import estimator.cli.table1 as table1


def test_generate_train_and_evaluate_write_table_one(tmp_path, monkeypatch) -> None:
    out = tmp_path / "run"
    monkeypatch.setattr(sys, "argv", ["vfts-table1", "--out", str(out), "--sessions", "1", "--test-sessions", "1", "--seconds", "1", "--batch", "8",
                                      "--iterations", "2", "--effort-iterations", "10", "--add-environments", "patterned"])
    assert table1.run() == 0  # the console script's entry point
    table = (out / "table1.md").read_text()
    for split in ("## test", "## seen"):
        assert split in table
    rows = json.loads((out / "table1.json").read_text())
    for split in ("test", "seen"):
        assert [r["method"] for r in rows[split]] == ["Zero-Guesser", "Mean-Guesser", "Effort Baseline", "VFTS-Net",
                                                     "VFTS-Net, tared at rest"]
        assert rows[split][-1]["rmse_f"] >= 0 and "tared over its first 0.5 s" in table
    assert (out / "data" / "seen").is_dir() and (out / "vfts" / "best.pt").is_file() and (out / "effort" / "best.pt").is_file()
    # the randomized background trains beside the default rooms, and is seen again in seen/
    assert (out / "data" / "train" / "patterned_tendon_0").is_dir() and (out / "data" / "train" / "bed_sheets_tendon_0").is_dir()
    assert (out / "data" / "seen" / "patterned_tendon_seen").is_dir()


def test_an_unknown_added_environment_is_named(monkeypatch, capsys, tmp_path) -> None:
    monkeypatch.setattr(sys, "argv", ["vfts-table1", "--out", str(tmp_path / "x"), "--add-environments", "stripes"])
    with pytest.raises(SystemExit) as done:
        table1.run()
    err = capsys.readouterr().err
    assert done.value.code == 2 and err.startswith("vfts-table1: ") and "unknown background 'stripes'" in err


def test_added_environments_default_to_patterned_and_none_trains_on_the_rooms_alone(tmp_path, monkeypatch) -> None:
    added = table1.added_environments
    assert added("patterned") == ("patterned",) and added("none") == () and added("") == ()
    with pytest.raises(ValueError, match="unknown background 'none'"):
        added("patterned,none")  # 'none' alone, not beside a name
    seen: list[tuple[str, ...]] = []

    def fake_make_data(*args) -> None:  # what main would generate, without generating it
        data, gripper, sessions, seconds, seed, test_sessions, extra, rooms = args
        assert rooms == 6  # six rooms per session by default
        seen.append(extra)
        raise SystemExit(0)

    monkeypatch.setattr(table1, "make_data", fake_make_data)
    for argv, expected in (([], ("patterned",)), (["--add-environments", "none"], ())):
        with pytest.raises(SystemExit):
            table1.main(["--out", str(tmp_path / "x"), *argv])
        assert seen[-1] == expected


def test_tared_errors_remove_each_sessions_offset_at_rest(tmp_path) -> None:
    import numpy as np

    rng = np.random.default_rng(0)
    true = rng.normal(size=(60, 6))
    t = np.tile(np.arange(30) / 30.0, 2)
    session = np.array(["a"] * 30 + ["b"] * 30)
    pred = true + np.where(session[:, None] == "a", 1.0, -2.0)  # a constant offset per session
    np.savez(tmp_path / "p.npz", pred=pred, true=true, session=session, t_image=t)
    e = table1.tared_errors(tmp_path / "p.npz")
    assert set(e) == {"rmse_f_axes", "rmse_t_axes", "rmse_f", "rmse_t"}
    assert max(e.values()) == pytest.approx(0.0, abs=1e-12)
    pred[45, 0] += 3.0  # an error after the rest period stays
    np.savez(tmp_path / "p.npz", pred=pred, true=true, session=session, t_image=t)
    e = table1.tared_errors(tmp_path / "p.npz")
    assert e["rmse_f"] == pytest.approx(np.sqrt(9.0 / 60), rel=1e-9)
    assert e["rmse_f_axes"] == pytest.approx(np.sqrt(9.0 / 180), rel=1e-9)  # over samples and 3 axes
