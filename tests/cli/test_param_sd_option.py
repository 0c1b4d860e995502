"""``contactpatch estimate --param-sd``: every malformed value is refused with the option's
name (exit 2), never blamed on the log nor silently reinterpreted (``m=5`` is not 500 %, a
repeated key is not "the last wins", ``ay_offset`` is in m/s^2, not a percentage)."""

from __future__ import annotations

import pytest

from _cli import run_cli_merged as run_cli
from contactpatch.cli.estimate import parse_param_sd
from contactpatch.errors import InputError


def test_valid_values_are_read_as_documented():
    assert parse_param_sd("") is None
    assert parse_param_sd("m=5%,iz=3.5%") == pytest.approx({"m": 0.05, "iz": 0.035})
    assert parse_param_sd("m=0.05") == pytest.approx({"m": 0.05})       # a bare fraction <= 1
    assert parse_param_sd("ay_offset=0.2") == pytest.approx({"ay_offset": 0.2})  # m/s^2
    assert set(parse_param_sd("none").values()) == {0.0}


@pytest.mark.parametrize("text, why", [
    ("m=inf%", "finite"), ("m=1e400", "finite"), ("m=nan", "finite"), ("m=-1%", ">= 0"),
    ("m=5", "500%"), ("m=5%,m=6%", "twice"), ("ay_offset=5%", "no %"),
    ("mass=5%", "unknown key"), ("m5%", "no '='"), ("m=abc%", "not a number")])
def test_malformed_values_are_refused_naming_the_option(text, why):
    with pytest.raises(InputError) as e:
        parse_param_sd(text)
    msg = str(e.value)
    assert "--param-sd" in msg and why in msg and e.value.file is None, msg
    assert e.value.channel == "param-sd"


def test_the_cli_exits_2_naming_the_option_not_the_log(tmp_path):
    log = tmp_path / "blc.csv"
    log.write_text("t,ax\n0,0\n0.001,0\n")
    code, text = run_cli(["estimate", str(log), "--out", str(tmp_path / "e.parquet"),
                          "--param-sd", "m=inf%"])
    assert code == 2, text
    assert "--param-sd 'm=inf%'" in text and "blc.csv" not in text, text
