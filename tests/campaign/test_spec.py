"""Campaign specs: the built-ins parse, every mistake names the file and the key (exit 2)."""

from __future__ import annotations

import pytest

from _cli import run_cli
from contactpatch.campaign.design import case_count
from contactpatch.campaign.spec import builtin_names, load_spec, parse_spec
from contactpatch.errors import InputError

GOOD = """
name = "t"
design = {monte_carlo = 3, seed = 1}
[factors]
manoeuvre = ["step-steer"]
m = {uniform = [-10, 10]}
"""


def test_builtin_campaigns_parse_with_their_sizes():
    names = builtin_names()
    assert names == ["drive-cycle-ident", "faults", "kh2012-production", "kh2012-robustness",
                     "smart-tyre", "st-friction"], names
    sizes = {n: case_count(load_spec(n)) for n in names}
    assert sizes["kh2012-robustness"] >= 300, sizes   # the N >= 300
    assert sizes == {"drive-cycle-ident": 80, "faults": 1220, "kh2012-production": 300,
                     "kh2012-robustness": 900,
                     "smart-tyre": 120, "st-friction": 144}, sizes
    kh = load_spec("kh2012-robustness")
    assert set(kh.varied) == {"manoeuvre", "noise", "identify_params", "m", "iz", "lf", "seed"}
    assert kh.factor("m").dist.args == (-10, 10) and kh.factor("iz").dist.args == (-7, 7)
    assert kh.factor("lf").dist.args == (-7, 7)


@pytest.mark.parametrize("text, key, words", [
    ('name = "x"\nfoo = 1\n[factors]\nmanoeuvre = "step-steer"', "foo", "unknown key"),
    ('[factors]\nmanoeuvre = "loop-the-loop"', "factors.manoeuvre", "not one of"),
    ('[factors]\nspeed_kph = 80', "factors.manoeuvre", "missing"),
    ('[factors]\nmanoeuvre = "step-steer"\nm = {uniform = [-10, 10]}', "factors.m",
     "monte_carlo"),
    ('design = {monte_carlo = 2}\n[factors]\nmanoeuvre = "step-steer"\nm = {uniform = [5, 1]}',
     "factors.m", "lo < hi"),
    ('design = {monte_carlo = 2}\n[factors]\nmanoeuvre = "step-steer"\nm = {gauss = [0, 1]}',
     "factors.m", "one of"),
    ('[factors]\nmanoeuvre = "step-steer"\nbrake_gain = [0.9, 1.1]', "factors.brake_gain",
     "cannot be varied today"),
    ('[factors]\nmanoeuvre = "step-steer"\nwheel_base = 2.7', "factors.wheel_base",
     "unknown factor"),
    ('[factors]\nmanoeuvre = "step-steer"\nspeed_kph = [80, -5]', "factors.speed_kph",
     "outside"),
    ('[factors]\nmanoeuvre = "step-steer"\nseed = 1.5', "factors.seed", "integer"),
    ('[factors]\nmanoeuvre = ["step-steer", "brake-lane-change"]\n[[exclude]]\nnoise = "paper"',
     "exclude[0].noise", "not a listed factor"),
    ('[factors]\nmanoeuvre = ["step-steer", "brake-lane-change"]\n[[exclude]]\n'
     'manoeuvre = "loop"', "exclude[0].manoeuvre", "not a level"),
    ('design = {monte_carlo = 2}\n[factors]\nmanoeuvre = "step-steer"\n'
     'speed_kph = {normal = [50, 20]}', "factors.speed_kph", "mean +- 4 sd reaches -30"),
    ('[factors]\nmanoeuvre = "step-steer"\nvehicle = "no-such.toml"', "factors.vehicle",
     "no such vehicle"),
    ('[factors]\nmanoeuvre = "step-steer"\nnoise = ["paper", "paper"]', "factors.noise",
     "twice"),
    ('design = "latin"\n[factors]\nmanoeuvre = "step-steer"', "design", "grid"),
    ('[factors]\nmanoeuvre = "step-steer"\n[estimate]\nwhat = ["forces", "tea"]',
     "estimate.what", "forces, speed, friction"),
    ('[factors]\nmanoeuvre = "step-steer"\nidentify_params = [true]\n[estimate]\n'
     'identify_params = false', "estimate.identify_params", "keep one"),
    ('pipeline = "wind-tunnel"\n[factors]\nmanoeuvre = "step-steer"', "pipeline", "unknown"),
    ('[factors]\nmanoeuvre = "step-steer"\n[[headline]]\nname = "x"', "headline[0].column",
     "missing"),
])
def test_a_mistake_names_the_file_and_the_key(tmp_path, text, key, words):
    path = tmp_path / "bad.toml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(InputError) as info:
        load_spec(path)
    exc = info.value
    assert exc.file == str(path) and exc.channel == key, (exc.file, exc.channel, str(exc))
    assert words in str(exc), str(exc)


def test_toml_syntax_error_gives_the_line(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text('name = "x"\n[factors]\nmanoeuvre = = "step-steer"\n', encoding="utf-8")
    with pytest.raises(InputError) as info:
        load_spec(path)
    assert info.value.file == str(path) and info.value.line == 3, str(info.value)


def test_cli_exit_2_with_one_line_naming_file_and_key(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text('[factors]\nmanoeuvre = "step-steer"\nm = {uniform = [-10, 10]}\n',
                    encoding="utf-8")
    code, out, err = run_cli(["campaign", "run", path, "--out", tmp_path / "o"])
    assert code == 2, (code, out, err)
    assert str(path) in err and "factors.m" in err and "Traceback" not in err, err
    assert not (tmp_path / "o").exists(), "nothing may be written for a bad spec"


def test_unknown_spec_name_lists_the_builtins(tmp_path):
    code, _, err = run_cli(["campaign", "run", "kh2013", "--out", tmp_path / "o"])
    assert code == 2 and "kh2012-robustness" in err, err


def test_hash_ignores_comments_and_presentation_but_not_factors():
    base = parse_spec(GOOD)
    assert parse_spec('# a comment\ndescription = "words"\n' + GOOD).hash == base.hash
    with_headline = GOOD.replace('[factors]', '[[headline]]\nname = "h"\ncolumn = "c"\n'
                                 'paper = 1.0\n[factors]')
    assert parse_spec(with_headline).hash == base.hash
    assert parse_spec(GOOD.replace("-10, 10", "-10, 11")).hash != base.hash
    assert parse_spec(GOOD.replace("seed = 1", "seed = 2")).hash != base.hash
    assert parse_spec("keep_logs = true\n" + GOOD).hash == base.hash


def test_paths_are_found_beside_the_spec_and_in_the_package_data(tmp_path):
    from contactpatch.campaign.params import params_of  # noqa: F401 - the table loads

    (tmp_path / "roads").mkdir()
    (tmp_path / "roads" / "split.toml").write_text(
        'surface = "asphalt_dry"\n[split]\nleft = "snow"\nright = "asphalt_dry"\n',
        encoding="utf-8")
    spec_path = tmp_path / "s.toml"
    spec_path.write_text('[factors]\nmanoeuvre = "straight-braking"\n'
                         'road = ["roads/split.toml", "snow", 0.5]\n'
                         'tyre = "suv_Pac02Tire.tir"\n', encoding="utf-8")
    spec = load_spec(spec_path)
    roads = spec.factor("road").values
    assert roads[0] == str((tmp_path / "roads" / "split.toml").resolve()), roads
    assert roads[1:] == ("snow", 0.5), roads
    assert spec.factor("tyre").values[0].endswith("vehicle/data/suv_Pac02Tire.tir")
    digests = dict(spec.files)
    assert roads[0] in digests and spec.factor("tyre").values[0] in digests, digests


def test_the_examples_parse():
    from pathlib import Path

    folder = Path(__file__).parents[2] / "examples" / "campaigns"
    specs = {p.stem: load_spec(p) for p in sorted(folder.glob("*.toml"))}
    assert set(specs) == {"quick-forces", "roads-and-cars", "smart-tyre-pressure",
                          "speed-abs"}, specs
    assert case_count(specs["quick-forces"]) == 40
    assert case_count(specs["roads-and-cars"]) == 12
    pressures = specs["smart-tyre-pressure"].factor("pressure_bar").values
    assert pressures == (1.4, 1.6, 1.8, 2.0, 2.2, 2.4, 2.6), pressures


def test_exclude_leaves_the_combinations_out_and_keeps_the_others_hashes():
    """kh2012-robustness leaves out paper noise with identification (that arm repeats the
    other bit for bit): 100 draws x 3 manoeuvres x 3 combinations; no excluded case appears,
    and a case keeps the hash it has without the exclusion."""
    from contactpatch.campaign.design import make_cases

    kh = load_spec("kh2012-robustness")
    cases = make_cases(kh)
    assert len(cases) == 900
    assert not any(c.params["noise"] == "paper" and c.params["identify_params"] for c in cases)
    combos = {(c.params["noise"], c.params["identify_params"]) for c in cases}
    assert combos == {("none", False), ("none", True), ("paper", False)}
    text = kh.text.replace('[[exclude]]\nnoise = "paper"\nidentify_params = true\n', "")
    assert text != kh.text
    full = {c.hash for c in make_cases(parse_spec(text))}
    assert {c.hash for c in cases} <= full and len(full) == 1200
