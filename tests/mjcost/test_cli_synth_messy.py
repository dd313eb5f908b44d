"""``mjcost synth --messy`` and the single property flags."""

from __future__ import annotations

import argparse

import pytest

from irl.data.synth import SynthOptions
from mjcost.app.cli import main
from mjcost.app.commands import synth


def _parse(argv: list[str]) -> argparse.Namespace:
    p = argparse.ArgumentParser()
    synth.register(p.add_subparsers())
    return p.parse_args(["synth", "out", "--action", "58=0.31", *argv])


def test_messy_preset_and_overrides():
    assert synth.synth_options(_parse([])) == SynthOptions()
    assert synth.synth_options(_parse(["--messy"])) == SynthOptions.messy()
    opts = synth.synth_options(_parse(["--messy", "--closer", "0", "--tilt", "5", "15"]))
    assert opts.p_closer == 0.0 and opts.tilt_deg == (5.0, 15.0)
    assert opts.spread_m == SynthOptions.messy().spread_m
    assert synth.synth_options(_parse(["--spread", "0.03"])).spread_m == 0.03


def test_messy_synth_writes_files(tmp_path, capsys):
    assert main(["synth", str(tmp_path), "--action", "58=0.27", "--demos", "2", "--messy"]) == 0
    out = capsys.readouterr().out
    assert "with SynthOptions(spread_m=0.025" in out and len(list(tmp_path.glob("*.skeleton"))) == 2


def test_bad_option_is_one_line_error(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:  # the option's range (mjcost.app.ranges)
        main(["synth", str(tmp_path), "--action", "58=0.27", "--closer", "2"])
    assert exc.value.code == 2
    assert "argument --closer: 2.0 is out of range; valid: a number 0 to 1" in (
        capsys.readouterr().err
    )
