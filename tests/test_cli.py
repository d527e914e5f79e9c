import subprocess
import sys

from suspctl.cli import main


def test_modes_prints_a_table(capsys):
    assert main(["modes", "study002"]) == 0
    out = capsys.readouterr().out
    assert "heave" in out and "wheel hop" in out and "f_n [Hz]" in out


def test_unknown_preset_exits_2_listing_valid_names(capsys):
    assert main(["modes", "nope"]) == 2
    err = capsys.readouterr().err
    assert "unknown preset 'nope'" in err and "study003" in err
    assert "Traceback" not in err


def test_command_line_entry_point_runs_without_traceback():
    proc = subprocess.run([sys.executable, "-m", "suspctl.cli", "modes", "bogus"],
                          capture_output=True, text=True)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr and "valid:" in proc.stderr
