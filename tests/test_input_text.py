"""Quantity texts that pint would read differently from what they say are refused, in one place.

pint drops commas ('19,5 MPa' is 195 MPa to it), ignores stray characters ('19 MPa!') and multiplies
numbers side by side ('19 MPa 3' is 57 MPa). units.check_text refuses all of them for flags, TOML
values (run --config, sweep configs) and CSV header units; comma lists ('--speeds 1mm/s,2mm/s')
still split, but a list that a decimal comma broke ('1,5mm/s') is refused too. TOML arrays are taken
where the flag takes a comma list (converge --levels). Everything runs in this process and fails
before any work starts.
"""

import math

import pytest

from rodbreak import cli
from rodbreak.cli.convergence import parse_levels
from rodbreak.cli.settings import CONVERGE_SETTINGS, convert
from rodbreak.studies.calibrate.tables import read_bench_table
from rodbreak.errors import ParameterError
from rodbreak.model.units import check_expression, parse_integer, parse_quantity, parse_range

from test_inputs import assert_one_error_line


def rodbreak(capsys, *args):
    """(exit code, stdout, stderr) of `rodbreak args...` run in this process."""
    capsys.readouterr()
    try:
        code = cli.main([str(a) for a in args])
    except SystemExit as exc:
        code = exc.code
    out, err = capsys.readouterr()
    return (0 if code is None else code), out, err


def one_error_line(result, *fragments) -> str:
    """The one stderr line of a refused call (exit code 2, no traceback), holding every fragment
    (test_inputs.assert_one_error_line on (code, out, err), its time not measured here)."""
    return assert_one_error_line((*result, 0.0), *fragments)


# --- decimal commas, at the Python level --------------------------------------------------------

#: (text, kind, option, what pint would have read, the text with a decimal point)
DECIMAL_COMMAS = [
    ("19,5 MPa", "stress", "--critical-stress", "'195 MPa'", "'19.5 MPa'"),
    ("3,8GPa", "stress", "--youngs-modulus", "'38GPa'", "'3.8GPa'"),
    ("1,5g/cm^3", "density", "--density", "'15g/cm^3'", "'1.5g/cm^3'"),
    ("2,7 rad", "angle", "--twist", "'27 rad'", "'2.7 rad'"),
    ("0,05", "dimensionless", "--strength-disorder", "'005'", "'0.05'"),
]


@pytest.mark.parametrize("text, kind, name, dropped, point", DECIMAL_COMMAS)
def test_decimal_comma_is_refused_with_the_decimal_point_text(text, kind, name, dropped, point):
    with pytest.raises(ParameterError) as info:
        parse_quantity(text, kind, name)
    message = str(info.value)
    assert message.startswith(f"{name}: '{text}' has a comma")
    assert f"it would read {dropped}" in message and message.endswith(f"write a decimal point: {point}")
    assert "\n" not in message


def test_thousands_separators_and_stray_commas_are_refused():
    with pytest.raises(ParameterError, match=r"^--length: '1,000' .*decimal point, '1\.000', or no thousands "
                                             r"separator, '1000'$"):
        parse_quantity("1,000", "length", "--length")
    with pytest.raises(ParameterError, match=r"write no thousands separator: '1000000 Pa'$"):
        parse_quantity("1,000,000 Pa", "stress", "--critical-stress")
    with pytest.raises(ParameterError, match=r"^--critical-stress: '19MPa,' has a comma.*give one value"):
        parse_quantity("19MPa,", "stress", "--critical-stress")


@pytest.mark.parametrize("text, kind, fragment", [
    ("19 MPa MPa", "stress", "repeats the unit 'MPa'"),
    ("5 %%", "dimensionless", "repeats the unit '%'"),          # pint: 5 percent**2 = 0.0005
    ("3 mm / / s", "speed", "not a number with units"),
    ("1.5.3 m", "length", "'1.5.3', which is not one number"),  # pint: 0.45 m
    ("1..5 m", "length", "'1..5', which is not one number"),
    ("19 MPa 3", "stress", "the number '3' after 'MPa'"),      # pint: 57 MPa
    ("1 000 m", "length", "the number '000' after '1'"),       # pint: 0 m
    ("2 1/2 m", "length", "the number '1' after '2'"),         # pint: 1 m
    ("5 % 3", "dimensionless", "the number '3' after '%'"),    # pint: 15 percent
    ("19 MPa;", "stress", "has ';'"),
    ("19 MPa!", "stress", "has '!'"),
    ("19 MPa#x", "stress", "has '#'"),
    ("1 m.s", "length", "has '.'"),
    ("05", "dimensionless", "'05', a number with a leading zero"),  # pint: 0
    ("007 m", "length", "'007', a number with a leading zero"),
    ("1_0 m", "length", "'1_0': write the number without underscores"),  # pint: 10 m
    ("6 // 4 m", "length", "'//' (floor division)"),                     # pint: 1 m
    ("19 +/- 1 MPa", "stress", "'+/-' (an uncertainty"),
])
def test_texts_pint_would_misread_are_refused(text, kind, fragment):
    with pytest.raises(ParameterError) as info:
        parse_quantity(text, kind, "--option")
    assert str(info.value).startswith(f"--option: {text!r} ") and fragment in str(info.value)


@pytest.mark.parametrize("text, kind, expected", [
    ("19.5 MPa", "stress", 19.5e6),
    ("3.8GPa", "stress", 3.8e9),
    ("1.5 g/cm^3", "density", 1500.0),
    ("2.7 rad", "angle", 2.7),
    ("0.05", "dimensionless", 0.05),
    ("1.68e4 1/s", "rate", 1.68e4),
    ("10 1/m", "curvature", 10.0),
    ("2.1e-6 kg*m^2", "moment_of_inertia", 2.1e-6),
    ("62 rad/s", "frequency", 62.0),
    ("90°", "angle", math.pi / 2),
    ("2 pi rad", "angle", 2 * math.pi),
    ("pi/2 rad", "angle", math.pi / 2),
    ("5 µm", "length", 5e-6),
    ("19\u00a0MPa", "stress", 19e6),
    ("1 meter per second", "speed", 1.0),
    ("1 m s^-1", "speed", 1.0),
    ("19e6 N/m²", "stress", 19e6),
    ("19 MPa + 3 MPa", "stress", 22e6),
    ("1/2 m", "length", 0.5),
    (".5 m", "length", 0.5),
    ("1E5 Pa", "stress", 1e5),
    ("-3 mm", "length", -3e-3),
    ("2 percent", "dimensionless", 0.02),
    ("2%", "dimensionless", 0.02),
    ("2‰", "dimensionless", 0.002),
    ("2×3 MPa", "stress", 6e6),
])
def test_right_texts_give_their_si_values(text, kind, expected):
    assert parse_quantity(text, kind, "--option") == pytest.approx(expected, rel=1e-12)


def test_integers_take_digits_only():
    for text in ("1_000", "1,000"):
        with pytest.raises(ParameterError, match=r"^--seed must be an integer, got .*no commas or underscores"):
            parse_integer(text, "--seed")
    assert parse_integer(" 1000 ", "--seed") == 1000


# --- comma lists -------------------------------------------------------------------------------

def test_comma_lists_still_split():
    assert parse_range("1mm/s,2mm/s", "speed", "--speeds") == pytest.approx([1e-3, 2e-3])
    assert parse_range("1 mm/s, 2 mm/s,", "speed", "--speeds") == pytest.approx([1e-3, 2e-3])
    assert parse_range("18cm,20cm", "length", "--end-distance") == pytest.approx([0.18, 0.2])
    assert parse_range("0.01,0.05", "dimensionless", "strength_disorder") == pytest.approx([0.01, 0.05])
    assert parse_range("0deg,300deg", "angle", "--twist") == pytest.approx([0.0, 300 * math.pi / 180])
    assert parse_range("0,0.5", "angle", "--twist") == pytest.approx([0.0, 0.5])  # plain numbers are SI


@pytest.mark.parametrize("text, kind, fragment", [
    ("1,5mm/s", "speed", "mixes plain numbers (1, read as m/s) with numbers with units: a decimal comma? "
                         "write a decimal point, '1.5mm/s'; else give every value its unit"),
    ("2,7 rad", "angle", "a decimal comma? write a decimal point, '2.7 rad'"),
    ("18,5cm,20cm", "length", "a decimal comma? write a decimal point, '18.5cm'"),
    ("1mm/s,2", "speed", "mixes plain numbers (2, read as m/s) with numbers with units: give every value"),
    ("0,05", "dimensionless", "has '0,05': a decimal comma? write a decimal point, '0.05'"),
    ("1,000", "speed", "has '1,000': a decimal comma? write a decimal point, '1.000', or no thousands "
                       "separator, '1000'"),
    ("19,5 MPa:20 MPa:3", "stress", "has a comma, which pint drops"),
])
def test_comma_lists_broken_by_a_decimal_comma_are_refused(text, kind, fragment):
    with pytest.raises(ParameterError) as info:
        parse_range(text, kind, "--speeds")
    assert str(info.value).startswith("--speeds: ") and fragment in str(info.value)


# --- through the commands ----------------------------------------------------------------------

@pytest.mark.parametrize("text, kind, name, dropped, point", DECIMAL_COMMAS)
def test_run_flags_with_a_decimal_comma(capsys, text, kind, name, dropped, point):
    result = rodbreak(capsys, "run", "--end-distance", "18cm", name, text)
    one_error_line(result, f"{name}: '{text}' has a comma", f"write a decimal point: {point}")


@pytest.mark.parametrize("args, fragment", [
    (("shape", "--end-distance", "18,5 cm"), "--end-distance: '18,5 cm' has a comma"),
    (("converge", "--critical-stress", "19,5 MPa"), "--critical-stress: '19,5 MPa' has a comma"),
    (("release", "--end-distance", "18cm", "--twist", "2,7 rad"), "--twist: '2,7 rad' has a comma"),
    (("impact", "--speed", "1,5m/s"), "--speed: '1,5m/s' mixes plain numbers"),
    (("quench", "--out", "{tmp}/q", "--speeds", "1,5mm/s"), "--speeds: '1,5mm/s' mixes plain numbers"),
    (("quench", "--out", "{tmp}/q", "--strength-disorder", "0,05"), "--strength-disorder: '0,05' has a comma"),
    (("phase-diagram", "--out", "{tmp}/p", "--end-distance", "18,5cm,20cm"),
     "--end-distance: '18,5cm,20cm' mixes plain numbers"),
    (("calibrate", "--strengths", "{data}/strengths.csv", "--strength-length", "24,5 cm"),
     "--strength-length: '24,5 cm' has a comma"),
])
def test_commands_refuse_a_decimal_comma(capsys, tmp_path, args, fragment):
    from pathlib import Path

    data = Path(__file__).resolve().parents[1] / "examples" / "data"
    args = [a.format(tmp=tmp_path, data=data) for a in args]
    one_error_line(rodbreak(capsys, *args), fragment, "decimal point")


def test_run_config_value_with_a_decimal_comma(capsys, tmp_path):
    config = tmp_path / "run.toml"
    config.write_text('end-distance = "18 cm"\ncritical_stress = "19,5 MPa"\n')
    one_error_line(rodbreak(capsys, "run", "--config", config),
                   "--critical-stress: '19,5 MPa' has a comma", "'195 MPa'", "write a decimal point: '19.5 MPa'")


@pytest.mark.parametrize("table, fragment", [
    ('[fixed]\ntwist = "0 deg"\nsigma_c = "19,5 MPa"\n', "sigma_c: '19,5 MPa' has a comma"),
    ('[fixed]\nsigma_c = "19 MPa"\n[grid]\ntwist = ["0 deg", "2,7 rad"]\n', "twist: '2,7 rad' has a comma"),
    ('[fixed]\nsigma_c = "19 MPa"\n[grid]\ntwist = "0,5 rad"\n',
     "twist: '0,5 rad' mixes plain numbers (0, read as rad)"),
    ('[fixed]\nsigma_c = "19 MPa"\n[grid]\nstrength_disorder = "0,05"\n', "strength_disorder: '0,05' has '0,05'"),
])
def test_sweep_config_values_with_a_decimal_comma(capsys, tmp_path, table, fragment):
    config = tmp_path / "sweep.toml"
    config.write_text('protocol = "twist"\n' + table)
    one_error_line(rodbreak(capsys, "sweep", config, "--out", tmp_path / "out"), fragment, "decimal point")


def test_csv_unit_header_with_a_decimal_comma(capsys, tmp_path):
    path = tmp_path / "calipers.csv"
    path.write_text('"diameter [0,1 mm]"\n14\n15\n')
    with pytest.raises(ParameterError, match=r"^column 'diameter \[0,1 mm\]': '0,1 mm' has a comma.*'0\.1 mm'$"):
        read_bench_table(path, {"diameter": "m"})
    one_error_line(rodbreak(capsys, "calibrate", "--calipers", path), "column 'diameter [0,1 mm]'",
                   "write a decimal point: '0.1 mm'")
    check_expression("kg*m^2", "column 'inertia [kg*m^2]'")  # a right unit passes
    with pytest.raises(ParameterError, match=r"^column 'length \[cm!\]': 'cm!' has '!'"):
        check_expression("cm!", "column 'length [cm!]'")


def test_csv_values_with_a_decimal_comma(capsys, tmp_path):
    # unquoted, each row holds one value more than the header: pandas made '1' an index of 40, 45
    shifted = tmp_path / "shifted.csv"
    shifted.write_text("diameter [mm]\n1,40\n1,45\n")
    with pytest.raises(ParameterError, match=r"hold more values than its header has columns: a decimal comma"):
        read_bench_table(shifted, {"diameter": "m"})
    two = tmp_path / "two.csv"
    two.write_text("length [cm],mass [g]\n10,1,5\n12,2,5\n")  # pandas: a RangeIndex 10, 12 and shifted columns
    one_error_line(rodbreak(capsys, "calibrate", "--weighing", two), f"--weighing {str(two)!r}: ",
                   "hold more values than its header")
    quoted = tmp_path / "quoted.csv"
    quoted.write_text('diameter [mm]\n1.38\n"1,40"\n"1,45"\n')
    with pytest.raises(ParameterError, match=r"finite numbers in every row, got '1,40' in data row 2: write a "
                                             r"decimal point \('1.40'\)"):
        read_bench_table(quoted, {"diameter": "m"})
    one_error_line(rodbreak(capsys, "calibrate", "--calipers", quoted), f"--calipers {str(quoted)!r}: ", "'1,40'")
    right = tmp_path / "right.csv"
    right.write_text("diameter [mm]\n1.40\n1.45\n")
    assert read_bench_table(right, {"diameter": "m"})["diameter"].tolist() == pytest.approx([1.4e-3, 1.45e-3])


# --- TOML arrays where the flag takes a comma list ----------------------------------------------

def test_levels_from_a_list_a_string_or_a_flag():
    setting = CONVERGE_SETTINGS["levels"]
    assert parse_levels(convert("levels", setting, [50, 100])) == [50, 100]
    assert parse_levels(convert("levels", setting, [50.0, 100])) == [50, 100]
    assert parse_levels(convert("levels", setting, "50,100")) == [50, 100]
    assert parse_levels(None) is None
    for bad in ([50, 100.5], [True, 100], ["50,5", 100], "50,1e2x"):
        with pytest.raises(cli.UserError, match=r"^--levels must be a comma list of integers"):
            parse_levels(convert("levels", setting, bad))
    for bad in ([100, 50], [50], "1,000", [1, 2], [50, 10 ** 9]):
        with pytest.raises(cli.UserError, match=r"^--levels must be at least two increasing element counts in "
                                                r"\[2, 20000\]"):
            parse_levels(convert("levels", setting, bad))


@pytest.fixture
def ladder_seen(monkeypatch):
    """converge_cascade replaced by one that refuses with the levels it was given (no physics)."""
    import rodbreak.experiments.convergence

    def fake(*args, levels=None, **kwargs):
        raise cli.UserError(f"levels seen: {levels!r}")

    monkeypatch.setattr(rodbreak.experiments.convergence, "converge_cascade", fake)


@pytest.mark.parametrize("line", ["levels = [50, 100]", 'levels = "50,100"', "levels = [50.0, 100]"])
def test_converge_config_levels_list(capsys, tmp_path, ladder_seen, line):
    config = tmp_path / "converge.toml"
    config.write_text(f'critical-stress = "19 MPa"\n{line}\n')
    one_error_line(rodbreak(capsys, "converge", "--config", config), "levels seen: [50, 100]")


def test_converge_levels_flag_and_refusals(capsys, tmp_path, ladder_seen):
    one_error_line(rodbreak(capsys, "converge", "--levels", "50,100,200"), "levels seen: [50, 100, 200]")
    config = tmp_path / "converge.toml"
    config.write_text("levels = [100, 50]\n")
    one_error_line(rodbreak(capsys, "converge", "--config", config),
                   "--levels must be at least two increasing element counts", "[100, 50]")
    config.write_text('levels = [50, "1,5"]\n')
    one_error_line(rodbreak(capsys, "converge", "--config", config), "--levels must be a comma list of integers")
    # arrays for single-valued settings are still refused, with the one-line message as before
    config.write_text("levels = [50, 100]\ntwist = [0, 1]\n")
    one_error_line(rodbreak(capsys, "converge", "--config", config), "--twist must be an angle", "got a list [0, 1]")


# --- integer flags: read as the input layer reads integers ---------------------------------------

@pytest.mark.parametrize("args, flag", [
    (["run", "--end-distance", "18cm", "--seed", "1_0"], "--seed"),
    (["run", "--end-distance", "18cm", "--seed", "1,0"], "--seed"),
    (["quench", "--out", "{tmp}/q", "--seed", "1_0"], "--seed"),
    (["quench", "--out", "{tmp}/q", "--samples", "2,0"], "--samples"),
    (["phase-diagram", "--out", "{tmp}/p", "--workers", "2_0"], "--workers"),
    (["impact", "--samples", "1,0"], "--samples"),
    (["impact", "--seed", "1_000"], "--seed"),
])
def test_integer_flags_take_digits_only(capsys, tmp_path, args, flag):
    # Python's int() reads '1_0' as 10: an integer flag is read by units.parse_integer instead
    args = [a.replace("{tmp}", str(tmp_path)) for a in args]
    one_error_line(rodbreak(capsys, *args), f"{flag} must be an integer", "no commas or underscores")
    assert list(tmp_path.iterdir()) == []


def test_integer_flags_read_plain_digits(capsys):
    from rodbreak.cli.settings import integer_parser

    assert integer_parser("--seed")("12") == 12 and integer_parser("--seed")(7) == 7
    code, out, err = rodbreak(capsys, "run", "--end-distance", "18cm", "--fracture-model", "paper",
                              "--duration", "10us", "--seed", "12", "--json")
    assert code == 0, err
