"""The command line: exit codes and the demo's output."""

from __future__ import annotations

from gvfield.cli import main


def test_demo_writes_the_simulation1_figure(tmp_path, capsys):
    assert main(["demo", "--out", str(tmp_path)]) == 0
    figure = tmp_path / "simulation1_field.png"
    assert figure.stat().st_size > 10_000
    assert figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert str(figure) in capsys.readouterr().out


def test_usage_errors_exit_with_2(capsys):
    assert main([]) == 2
    assert main(["no-such-command"]) == 2
    assert "invalid choice" in capsys.readouterr().err


def test_help_exits_with_0(capsys):
    assert main(["--help"]) == 0
    assert "demo" in capsys.readouterr().out
