"""Whatever a user types (flags, TOML config values, CSV header units) is a right SI value or one
error line with exit code 2: no silent wrong answer, no traceback, no hang.

All in process (rodbreak.cli.main with capfd, or units/cli/calibrate functions directly). The
expressions that used to hang pint (9**9**9) run under a faulthandler watchdog, so a regression
fails the run instead of stalling it.
"""

import faulthandler
import json
import math
import os
import re
import string
import time

import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from rodbreak.studies import calibrate as cal
from rodbreak import cli
from rodbreak.errors import ParameterError
from rodbreak.model.units import check_expression, parse_integer, parse_quantity

#: hypothesis examples a property test draws: more in the slow set
EXAMPLES = 100 if os.environ.get("RODBREAK_SLOW") == "1" else 20

#: the flags that keep a cascade run to milliseconds
FAST_RUN = ("--fracture-model", "paper", "--duration", "1us")  # the paper model: 50 elements
#: seconds any one command may take
TIME_LIMIT = 5.0


@pytest.fixture
def watchdog():
    """Kill the test process (with tracebacks) if a call hangs, rather than stalling the run."""
    faulthandler.dump_traceback_later(120, exit=True)
    yield
    faulthandler.cancel_dump_traceback_later()


def rodbreak(capfd, *args):
    """(exit code, stdout, stderr, seconds) of `rodbreak args...` run in this process."""
    capfd.readouterr()
    start = time.perf_counter()
    try:
        code = cli.main([str(a) for a in args])
    except SystemExit as exc:
        code = exc.code
    seconds = time.perf_counter() - start
    out, err = capfd.readouterr()
    return (0 if code is None else code), out, err, seconds


def assert_one_error_line(result, *fragments):
    """Exit code 2, one stderr line 'rodbreak: error: ...' holding the fragments, no traceback."""
    code, out, err, seconds = result
    lines = err.strip().splitlines()
    assert code == 2, (code, out, err)
    assert "Traceback" not in err
    assert len(lines) == 1 and lines[0].startswith("rodbreak: error: "), lines
    for fragment in fragments:
        assert fragment in lines[0], (fragment, lines[0])
    assert seconds < TIME_LIMIT, seconds
    return lines[0]


def assert_ok_or_one_error_line(result, check_output=None):
    """The contract of every outcome: exit 0 with valid output, or exit 2 with one error line."""
    code, out, err, seconds = result
    event(f"exit code {code}")
    assert "Traceback" not in err, err
    assert seconds < TIME_LIMIT, seconds
    if code == 0:
        assert all(line.startswith(("rodbreak: warning:", "rodbreak: note:"))
                   for line in err.strip().splitlines()), err
        payload = json.loads(out)
        if check_output is not None:
            check_output(payload)
    else:
        assert_one_error_line(result)


def write_config(tmp_path, content, name="c.toml"):
    path = tmp_path / name
    path.write_bytes(content if isinstance(content, bytes) else content.encode("utf-8"))
    return path


# --- 1. scaled dimensionless units keep their factor ---------------------------------------

@pytest.mark.parametrize("text, expected", [
    ("2 percent", 0.02), ("1 mm/m", 1e-3), ("30 percent", 0.3), ("0.3", 0.3), ("1e3 ppm", 1e-3),
    ("0.3 dimensionless", 0.3),
])
def test_scaled_dimensionless_units_keep_their_factor(text, expected):
    assert parse_quantity(text, "dimensionless", "--poisson-ratio") == pytest.approx(expected, rel=1e-12)


def test_scaled_ratio_reaches_the_settings_and_the_result(capfd):
    setting = cli.RUN_SETTINGS["strength-disorder"]
    assert cli.convert("strength-disorder", setting, "2 percent") == pytest.approx(0.02)
    assert cli.convert("poisson-ratio", cli.RUN_SETTINGS["poisson-ratio"], "30 percent") == pytest.approx(0.3)
    base = ("shape", "--json", "--elements", "50", "--end-distance", "18cm", "--twist", "1rad")
    percent = rodbreak(capfd, *base, "--poisson-ratio", "30 percent")
    plain = rodbreak(capfd, *base, "--poisson-ratio", "0.3")
    assert percent[0] == plain[0] == 0, (percent[2], plain[2])
    assert json.loads(percent[1]) == json.loads(plain[1])


def test_one_unit_registry_in_the_package():
    from pathlib import Path

    import rodbreak
    from rodbreak.model import units

    makers = sorted(p.name for p in Path(rodbreak.__file__).parent.rglob("*.py")
                    if "UnitRegistry(" in p.read_text() or "get_application_registry" in p.read_text())
    assert makers == ["units.py"]
    assert units.registry() is units.registry()


def test_ratios_and_angles_are_not_confused():
    with pytest.raises(ParameterError, match="not an angle"):
        parse_quantity("2 percent", "angle", "--twist")
    with pytest.raises(ParameterError, match="an angle, not a ratio"):
        parse_quantity("0.3 rad", "dimensionless", "--poisson-ratio")
    with pytest.raises(ParameterError, match="units of dimensionless"):
        parse_quantity("2 percent", "length", "--end-distance")


def test_scaled_ratio_in_a_csv_header(tmp_path):
    path = tmp_path / "trials.csv"
    path.write_text("fragments [percent], speed [mm/s]\n200, 3\n")
    table = cal.read_bench_table(path, {"fragments": ""}, optional={"speed": "m/s"})
    assert table["fragments"].tolist() == pytest.approx([2.0])
    assert table["speed"].tolist() == pytest.approx([3e-3])


# --- 2. a list or table where one value is expected -----------------------------------------

@pytest.mark.parametrize("line, name", [
    ("end-distance = [0.5, 0.18]", "--end-distance"),
    ("end-distance = {a = 1}", "--end-distance"),
    ("twist = [1, 2]", "--twist"),
    ("criterion = ['paper']", "--criterion"),
    ("free-fragments = [true]", "--free-fragments"),
    ("seed = [1]", "--seed"),
    ("elements = [50]", "--elements"),
])
def test_config_list_or_table_for_one_value_is_refused(capfd, tmp_path, line, name):
    config = write_config(tmp_path, line + "\n")
    message = assert_one_error_line(rodbreak(capfd, "run", "--config", config, *FAST_RUN), name)
    assert "list" in message or "table" in message


def test_sweep_table_for_an_axis_value_is_refused_but_grid_lists_work():
    with pytest.raises(ParameterError, match="twist must be an angle .*got a table"):
        cli.sweep_points({"protocol": "twist", "grid": {"twist": {"a": 1}, "end_distance": ["19cm"]}})
    with pytest.raises(ParameterError, match="twist .*got a list"):
        cli.sweep_points({"protocol": "twist", "grid": {"twist": [[1, 2]], "end_distance": ["19cm"]}})
    with pytest.raises(ParameterError, match="min_fragment_length .*got a list"):
        cli.sweep_points({"protocol": "twist", "grid": {"twist": ["0deg"]},
                          "fixed": {"min_fragment_length": ["3cm", "4cm"]}})
    points = cli.sweep_points({"protocol": "twist", "grid": {"twist": ["0deg", "90deg"],
                                                             "end_distance": ["19cm", "22cm"]}})
    assert len(points) == 4
    assert sorted({p["twist"] for p in points}) == pytest.approx([0.0, math.pi / 2])


def test_sweep_table_through_the_command(capfd, tmp_path):
    config = write_config(tmp_path, 'protocol = "twist"\n[grid]\ntwist = {a = 1}\nend_distance = ["19cm"]\n')
    assert_one_error_line(rodbreak(capfd, "sweep", config, "--out", tmp_path / "out"), "twist", "table")


# --- 3. exponents bounded before pint evaluates them --------------------------------------

HUGE = ["9**9**9 m", "9^9^9 m", "10**400 m", "((9**99)**99)**99 m", "m**9**9", "(10 m)**400",
        "2**10000 cm", "m⁹⁹⁹⁹⁹⁹⁹⁹⁹", "10**-400 m", "1" * 80 + " m"]


@pytest.mark.parametrize("text", HUGE)
def test_huge_exponents_are_refused_before_pint(text):
    start = time.perf_counter()
    with pytest.raises(ParameterError, match="--end-distance"):
        check_expression(text, "--end-distance")
    with pytest.raises(ParameterError, match="--end-distance"):
        parse_quantity(text, "length", "--end-distance")
    assert time.perf_counter() - start < 0.5


def test_ranges_are_bounded():
    from rodbreak.model.units import parse_range

    assert parse_range("0deg:90deg:3", "angle", "--twist") == pytest.approx([0.0, math.pi / 4, math.pi / 2])
    for text in ("0:1:99999999999", "0:1:" + "9" * 5000, "0:1:0"):
        with pytest.raises(ParameterError, match="--end-distance: count must be an integer in"):
            parse_range(text, "length", "--end-distance")
    with pytest.raises(ParameterError, match="--end-distance: .*too large"):
        parse_range("0 m:9**9**9 m:3", "length", "--end-distance")
    with pytest.raises(ParameterError, match="--end-distance .*got a list"):
        parse_range([0x1 << 20000], "length", "--end-distance")


@pytest.mark.parametrize("text, expected", [
    ("2**0.5 m", math.sqrt(2)), ("1e-3**2 m", 1e-6), ("1**(9**9) m", 1.0), ("10**300 nm", 1e291),
    ("3 m**2 / m", 3.0), ("18 cm", 0.18),
])
def test_bounded_exponents_still_work(text, expected):
    assert parse_quantity(text, "length", "--end-distance") == pytest.approx(expected)


def test_huge_exponents_in_flags_configs_and_csv_headers(capfd, tmp_path, watchdog):
    for text in ("9**9**9 m", "10**400 m"):
        assert_one_error_line(rodbreak(capfd, "shape", "--elements", "50", f"--end-distance={text}"),
                              "--end-distance")
        config = write_config(tmp_path, f'end-distance = "{text}"\n')
        assert_one_error_line(rodbreak(capfd, "run", "--config", config, *FAST_RUN), "--end-distance")
        csv = tmp_path / "calipers.csv"
        csv.write_text(f"diameter [{text.replace(' m', ' mm')}]\n1.4\n1.5\n")
        assert_one_error_line(rodbreak(capfd, "calibrate", "--calipers", csv, "--json"), "diameter")
    csv.write_text("diameter [mm^9^9]\n1.4\n1.5\n")
    assert_one_error_line(rodbreak(capfd, "calibrate", "--calipers", csv, "--json"), "diameter")


@pytest.mark.parametrize("line, name", [
    ("end-distance = 1" + "0" * 400, "--end-distance"),
    ("seed = 1" + "0" * 400, "--seed"),
    ("elements = 1" + "0" * 400, "--elements"),
    ("seed = 0x" + "f" * 5000, "--seed"),
    ("elements = inf", "--elements"),
    ("end-distance = inf", "--end-distance"),
    ("end-distance = nan", "--end-distance"),
    ("twist = 1" + "0" * 5000, "not valid TOML"),
])
def test_huge_toml_numbers_are_one_line(capfd, tmp_path, line, name):
    config = write_config(tmp_path, line + "\n")
    assert_one_error_line(rodbreak(capfd, "run", "--config", config, *FAST_RUN), name)


# --- 4. binary and non-UTF-8 files ----------------------------------------------------------

BINARY = [b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR\xff\xfe", b"twist = \"\xb5\"\n", b"\xff\xfe\x00\x00",
          b"\x00\x01\x02end-distance = 0.1\n"]


@pytest.mark.parametrize("content", BINARY)
def test_binary_config_is_one_line(capfd, tmp_path, content):
    config = write_config(tmp_path, content)
    assert_one_error_line(rodbreak(capfd, "run", "--config", config, *FAST_RUN), str(config))


@pytest.mark.parametrize("content", BINARY + ["diameter [\u00b5m]\n1400\n1500\n".encode("latin-1")])
def test_binary_csv_is_one_line(capfd, tmp_path, content):
    csv = tmp_path / "calipers.csv"
    csv.write_bytes(content)
    assert_one_error_line(rodbreak(capfd, "calibrate", "--calipers", csv, "--json"))


def test_load_config_messages(tmp_path):
    with pytest.raises(cli.UserError, match="not UTF-8"):
        cli.load_config(write_config(tmp_path, b"\xff\xfe"))
    with pytest.raises(cli.UserError, match="same setting"):
        cli.load_config(write_config(tmp_path, 'end_distance = "18cm"\nend-distance = "19cm"\n'))
    assert cli.load_config(write_config(tmp_path, 'end_distance = "18cm"\n')) == {"end-distance": "18cm"}


# --- 5. a plain number for an angle is radians ---------------------------------------------

def test_plain_number_beyond_two_pi_for_an_angle_is_refused(capfd, tmp_path):
    assert_one_error_line(rodbreak(capfd, "shape", "--elements", "50", "--end-distance", "18cm", "--twist", "90"),
                          "--twist", "a plain number is radians; did you mean 90 deg?")
    config = write_config(tmp_path, 'twist = 300\nend-distance = "18cm"\n')
    assert_one_error_line(rodbreak(capfd, "run", "--config", config, *FAST_RUN),
                          "a plain number is radians; did you mean 300 deg?")
    assert parse_quantity("6", "angle", "--twist") == 6.0
    assert parse_quantity(-6.0, "angle", "--twist") == -6.0
    assert parse_quantity("90 deg", "angle", "--twist") == pytest.approx(math.pi / 2)
    assert parse_quantity("7 rad", "angle", "--twist") == 7.0
    with pytest.raises(ParameterError, match="did you mean 360 deg"):
        cli.sweep_points({"protocol": "twist", "grid": {"twist": "0:360:3", "end_distance": ["19cm"]}})


# --- 6. bool and int settings ---------------------------------------------------------------

@pytest.mark.parametrize("line, fragment", [
    ("free-fragments = 1", "--free-fragments must be true or false, got 1"),
    ('free-fragments = "yes"', "--free-fragments must be true or false"),
    ("seed = 2.7", "--seed must be an integer, got 2.7"),
    ("seed = true", "--seed must be an integer, got True"),
    ('seed = "abc"', "--seed must be an integer"),
    ("elements = 2.5", "n_elements"),
    ("elements = true", "n_elements"),
    ('twist = true', "--twist must be an angle"),
    ("twist = 1979-05-27", "--twist must be an angle"),
])
def test_bool_and_int_settings_are_one_line(capfd, tmp_path, line, fragment):
    config = write_config(tmp_path, line + '\nend-distance = "18cm"\n')
    assert_one_error_line(rodbreak(capfd, "run", "--config", config, *FAST_RUN), fragment)


def test_integers_are_exact():
    assert parse_integer(12345678901234567891 // 2, "--seed") == 12345678901234567891 // 2
    assert parse_integer("7", "--seed") == 7 and parse_integer(3.0, "--seed") == 3
    assert parse_integer("1e3", "--seed") == 1000
    for bad in (2.7, True, "abc", [1], math.inf, "1" * 60, 2 ** 70):
        with pytest.raises(ParameterError, match="--seed must be an integer"):
            parse_integer(bad, "--seed")


# --- properties: every outcome is a result or one error line, quickly ----------------------

UNITS = ["", "m", "cm", "mm", "um", "km", "in", "ft", "deg", "rad", "turn", "percent", "mm/m", "pi", "s",
         "kg", "Pa", "MPa", "1/s", "m^2", "m**-1", "m/s", "dimensionless", "Hz", "g/cm^3"]
#: decimal commas ('19,500'), which pint drops: each must be refused, never read as 19500
decimal_commas = st.floats(0.0, 30.0).map(lambda x: f"{x:.3f}".replace(".", ","))
numbers_text = st.one_of(
    st.integers(-10 ** 30, 10 ** 30).map(str),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.floats(0.0, 0.3).map(lambda x: f"{x:.4g}"),
    decimal_commas,
)
quantities = st.builds(lambda n, sep, unit: f"{n}{sep}{unit}", numbers_text, st.sampled_from(["", " "]),
                       st.sampled_from(UNITS))
powers = st.builds(lambda a, op, b, c, unit: f"{a}{op}{b}{op}{c} {unit}", st.integers(-99, 10 ** 6),
                   st.sampled_from(["**", "^"]), st.integers(-999, 999), st.integers(-9, 99),
                   st.sampled_from(UNITS))
lengths = st.builds(lambda x, unit: f"{x:.4g} {unit}", st.floats(0.0, 30.0), st.sampled_from(["cm", "in", "mm", "m"]))
flag_values = st.one_of(
    lengths, quantities, powers,
    st.text(max_size=30),
    st.text(alphabet=string.digits + ".,eE+-*/^() %" + "mcdegrad", max_size=30),
)


def _shape_is_valid(payload):
    assert 0.0 <= payload["end_distance_m"] <= 0.24 + 1e-9
    assert math.isfinite(payload["energy_j"]) and payload["n_elements"] == 50


@settings(max_examples=EXAMPLES, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(value=flag_values)
def test_property_any_end_distance_flag(capfd, watchdog, value):
    result = rodbreak(capfd, "shape", "--json", "--elements", "50", f"--end-distance={value}")
    assert_ok_or_one_error_line(result, _shape_is_valid)
    if "," in value:  # pint would drop the comma: refused, whatever else the text holds
        assert_one_error_line(result, "--end-distance: ", "has a comma, which pint drops")


@settings(max_examples=EXAMPLES, deadline=None)
@given(number=st.floats(0.0, 1e6), digits=st.integers(1, 4), unit=st.sampled_from(["", " cm", "MPa", " mm/s", " deg"]))
def test_property_decimal_comma_refused_and_decimal_point_read(number, digits, unit):
    kind = {"": "dimensionless", " cm": "length", "MPa": "stress", " mm/s": "speed", " deg": "angle"}[unit]
    point = f"{number:.{digits}f}{unit}"
    comma = point.replace(".", ",")
    with pytest.raises(ParameterError, match=f"^--x: {re.escape(repr(comma))} has a comma, which pint drops"):
        parse_quantity(comma, kind, "--x")
    scale = {"": 1.0, " cm": 1e-2, "MPa": 1e6, " mm/s": 1e-3, " deg": math.pi / 180}[unit]
    assert parse_quantity(point, kind, "--x") == pytest.approx(float(point[:len(point) - len(unit)]) * scale)


def toml_value(value) -> str:
    """value as TOML (basic strings, arrays, inline tables)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value).replace("\x7f", "\\u007f")
    if isinstance(value, list):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    return "{" + ", ".join(f"{k} = {toml_value(v)}" for k, v in value.items()) + "}"


CONFIG_KEYS = ["twist", "end-distance", "end_distance", "seed", "free-fragments", "poisson-ratio",
               "strength-disorder", "criterion", "min-fragment-length", "elements", "bogus"]
scalars = st.one_of(st.booleans(), st.sampled_from([10 ** 400, -10 ** 30, 2 ** 64]), st.integers(-10, 10 ** 6),
                    st.floats(), quantities, powers, st.text(max_size=20),
                    st.sampled_from(["18 cm", "0.2", "30 deg", "2 percent", "paper", "auto", "18,5 cm", "0,05"]))
config_values = st.recursive(scalars, lambda inner: st.one_of(
    st.lists(inner, max_size=3), st.dictionaries(st.sampled_from(["a", "b"]), inner, max_size=2)), max_leaves=4)
#: values each setting may take when right (documents mix them with wrong ones)
GOOD = {"twist": st.sampled_from(["0 deg", "300 deg", 0.5, "1 rad", "2 pi rad"]),
        "end-distance": st.sampled_from(["18 cm", "0.2", 0.19, "7 in"]),
        "seed": st.integers(0, 2 ** 40), "free-fragments": st.booleans(),
        "poisson-ratio": st.sampled_from(["30 percent", 0.3, "0.25"]),
        "strength-disorder": st.sampled_from(["2 percent", 0.0, "20 mm/m"]),
        "criterion": st.sampled_from(["paper", "von_mises", "principal"]),
        "min-fragment-length": st.sampled_from(["3 cm", 0.036])}
good_settings = st.sets(st.sampled_from(sorted(GOOD))).flatmap(
    lambda keys: st.fixed_dictionaries({key: GOOD[key] for key in keys}))
wrong_settings = st.dictionaries(st.sampled_from(CONFIG_KEYS), config_values, max_size=2)
documents = st.one_of(
    st.tuples(good_settings, st.one_of(st.just({}), wrong_settings)).map(
        lambda parts: "".join(f"{k} = {toml_value(v)}\n" for k, v in {**parts[0], **parts[1]}.items())),
    st.binary(max_size=120),
    st.text(max_size=80),
)


def _run_is_valid(payload):
    assert payload["n_fragments"] >= 1


@settings(max_examples=EXAMPLES, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(document=documents)
def test_property_any_config_document(capfd, tmp_path, watchdog, document):
    if isinstance(document, str):
        document = ('end-distance = "18 cm"\n' if "end" not in document else "") + document
    config = write_config(tmp_path, document)
    result = rodbreak(capfd, "run", "--json", "--config", config, *FAST_RUN)
    assert_ok_or_one_error_line(result, _run_is_valid)


def test_shape_disorder_is_relaxed_and_says_so(capfd):
    # unrelaxed, 0.1 mm of disorder used to report sigma_c = 35.6 MPa for this 18.3 MPa state
    runs = [rodbreak(capfd, "run", "--end-distance", "18cm", *FAST_RUN, "--json", *extra)
            for extra in ((), ("--shape-disorder", "0.1mm", "--seed", "1"))]
    assert [code for code, *_ in runs] == [0, 0]
    plain, moved = (json.loads(out) for _, out, _, _ in runs)
    assert moved["sigma_c_pa"] == pytest.approx(plain["sigma_c_pa"], rel=1e-9)
    assert moved["shape_disorder_m"] == pytest.approx(1e-4)
    assert "relaxed back to the same equilibrium" in runs[1][2]
    assert runs[0][2] == ""
