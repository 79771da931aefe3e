"""A result that cannot be written when the run ends (the disk filled up during the run) is
not lost: `run` prints the summary, then the result JSON on stdout, and says in one line
which file failed and why (exit 1)."""

from __future__ import annotations

import errno
import json

from run_files import WALK_MISSION

import joistbt.runtime.session
from joistbt.cli import main


def test_a_full_disk_at_the_end_prints_the_result_instead(tmp_path, monkeypatch, capsys):
    (tmp_path / "walk.yaml").write_text(WALK_MISSION)

    def full(path, data):
        raise OSError(errno.ENOSPC, "No space left on device", str(path))

    monkeypatch.setattr(joistbt.runtime.session, "write_json", full)
    code = main(["run", str(tmp_path / "walk.yaml"), "--world", "paper-test-1",
                 "--time-limit", "0.5", "--result", str(tmp_path / "r.json")])
    out, err = capsys.readouterr()
    assert code == 1
    assert err.strip() == (f"joistbt run: error: --result {tmp_path / 'r.json'}: cannot "
                           "write the result: No space left on device")
    assert "outcome: stopped (FAILURE)" in out and "reason: time limit 0.5 s reached" in out
    result = json.loads(out[out.index("\n{") + 1:])
    assert result["status"] == "FAILURE" and result["world"] == "paper-test-1"
    assert not (tmp_path / "r.json").exists()
