"""The seams of the experiment registries: a protocol defined only here, registered with
rodbreak.register_protocol, runs through rb.run_point and `rodbreak sweep` like a built-in one, with
its own setting parsed, checked and reported; so does a stress criterion defined here, registered in
the criteria table; the settings registry holds each default once.

The protocol: the rod bent until its ends have closed by a given fraction of its length,
compression c (its own setting, in (0, 1)), then let break as the twist protocol replays a
measured trial: D = L (1 - c). Its results must be the twist protocol's at that end distance,
bit for bit, plus the compression it ran with.
"""

import json
import math

import pytest

import rodbreak as rb
from rodbreak import cli
from rodbreak.experiments import registry as registry
from rodbreak.errors import ParameterError
from rodbreak.model import criteria

#: the paper's model and mesh with a short cascade: a run takes a fraction of a second
FAST = {"fracture_model": "paper", "n_elements": 50, "duration": 2e-4, "min_fragment_length": 0.03}


class Compression(rb.Protocol):
    """Bend to D = L (1 - compression), then the twist protocol's replay there."""

    name = "compression"
    settings = {"compression": rb.Setting("dimensionless", None, "how far the ends have closed, a fraction of "
                                          "the rod length L, in (0, 1), e.g. 0.25", low=0.0, high=1.0)}

    @classmethod
    def parse(cls, params, context):
        """({'end_distance': L (1 - c), 'critical_stress': None}, lambda, sigma_c) from the compression."""
        if params.get("compression") is None:
            raise ParameterError("protocol 'compression' needs a compression (e.g. compression = 0.25)")
        compression = float(registry.check_setting("compression", params.pop("compression")))
        if not 0.0 < compression < 1.0:
            raise ParameterError(f"compression must be in (0, 1), got {compression:g}")
        material = context.material
        end_distance = material.length * (1.0 - compression)
        return ({"end_distance": end_distance, "critical_stress": None, "compression": compression},
                material.min_fragment_length, material.critical_stress)

    @classmethod
    def _twist(cls, spec):
        """The twist protocol's PointSpec at the same end distance."""
        from rodbreak.experiments.protocols import PointSpec

        return PointSpec("twist", spec.material, {k: v for k, v in spec.settings.items() if k != "compression"})

    @classmethod
    def run(cls, spec, ladders=None):
        """The twist protocol's replay at D = L (1 - compression)."""
        return registry.protocol_class("twist").run(cls._twist(spec), ladders)

    @classmethod
    def plan(cls, spec):
        """The twist protocol's plan at that end distance."""
        return registry.protocol_class("twist").plan(cls._twist(spec))

    @classmethod
    def summary(cls, result):
        """The cascade's results and the compression it ran at, 1 - D / L."""
        out = super().summary(result)
        out["compression"] = 1.0 - result.settings.end_distance / result.initial.material.length
        return out


@pytest.fixture
def compression():
    """The Compression protocol, registered for one test (and removed after it: the built-in
    protocols' messages list only their names)."""
    rb.register_protocol(Compression)
    yield Compression
    registry.unregister_protocol("compression")


def test_a_registered_protocol_and_its_setting_are_known_everywhere(compression):
    from rodbreak.experiments.protocols import POINT_KINDS, PROTOCOLS
    from rodbreak.studies.sweep.config import setting_kinds

    assert registry.protocol_class("compression") is compression
    assert PROTOCOLS == ("twist", "quench", "impact", "compression")
    assert POINT_KINDS["compression"] == "dimensionless" and setting_kinds()["compression"] == "dimensionless"
    with pytest.raises(ParameterError, match=r"compression must be in \[0, 1\], got 1.5"):
        rb.run_point({"protocol": "compression", "compression": 1.5, **FAST})
    with pytest.raises(ParameterError, match="needs a compression"):
        rb.run_point({"protocol": "compression", **FAST})
    with pytest.raises(ParameterError, match="unknown settings"):  # the protocol's setting is its own
        rb.run_point({"protocol": "twist", "end_distance": 0.18, "compression": 0.25, **FAST})


def test_unregistering_leaves_the_built_in_protocols(compression):
    registry.unregister_protocol("compression")
    from rodbreak.experiments.protocols import POINT_KINDS, PROTOCOLS

    assert PROTOCOLS == ("twist", "quench", "impact") and "compression" not in POINT_KINDS
    with pytest.raises(ParameterError, match="protocol must be one of 'twist', 'quench', 'impact', got 'compression'"):
        rb.run_point({"protocol": "compression", "compression": 0.25})
    rb.register_protocol(compression)  # for the fixture's teardown


def test_a_setting_declared_again_with_another_kind_is_refused():
    class Clash(rb.Protocol):
        name = "clash"
        settings = {"speed": rb.Setting("length", None, "not a speed")}

    with pytest.raises(ValueError, match="'speed' is already declared as a speed, not a length"):
        rb.register_protocol(Clash)
    assert "clash" not in registry.PROTOCOL_CLASSES
    with pytest.raises(TypeError, match="Protocol subclass"):
        rb.register_protocol(dict)


def test_run_point_runs_the_registered_protocol_as_the_twist_protocol_at_its_end_distance(compression):
    length = rb.preset("spaghetti").length
    ran = rb.run_point({"protocol": "compression", "compression": 0.25, **FAST})
    twist = rb.run_point({"protocol": "twist", "end_distance": 0.75 * length, **FAST})
    assert ran["compression"] == pytest.approx(0.25, abs=1e-12)
    assert ran["end_distance_m"] == pytest.approx(0.75 * length, rel=1e-12)
    assert ran.pop("compression") is not None and ran == twist  # the same cascade, bit for bit
    assert ran["n_fragments"] >= 2 and sum(ran["fragment_lengths_m"]) == pytest.approx(length, rel=1e-12)
    assert min(ran["fragment_lengths_m"]) >= 0.03 - 1e-12  # no piece below lambda


def test_rodbreak_sweep_runs_the_registered_protocol(compression, tmp_path, capsys):
    config = tmp_path / "sweep.toml"
    config.write_text('protocol = "compression"\n[grid]\ncompression = [0.2, 0.25]\n'
                      '[fixed]\nfracture_model = "paper"\nn_elements = 50\nduration = "0.2 ms"\n'
                      'min_fragment_length = "3 cm"\n')
    assert cli.main(["sweep", str(config), "--out", str(tmp_path / "out"), "--workers", "1", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["points"] == 2 and summary["errors"] == 0
    import pandas as pd

    table = pd.read_csv(tmp_path / "out" / "results.csv")
    length = rb.preset("spaghetti").length
    assert list(table["compression"]) == [0.2, 0.25]
    assert list(table["result_compression"]) == pytest.approx([0.2, 0.25], abs=1e-12)
    assert list(table["end_distance_m"]) == pytest.approx([0.8 * length, 0.75 * length], rel=1e-12)
    direct = rb.run_point({"protocol": "compression", "compression": 0.25, **FAST})
    assert int(table["n_fragments"].iloc[1]) == direct["n_fragments"]
    assert json.loads(table["fragment_lengths_m"].iloc[1]) == pytest.approx(direct["fragment_lengths_m"], rel=1e-12)


def test_a_bad_setting_of_the_registered_protocol_is_one_line_naming_it(compression, tmp_path, capsys):
    config = tmp_path / "sweep.toml"
    config.write_text('protocol = "compression"\n[grid]\ncompression = [0.25, 1.5]\n'
                      '[fixed]\nfracture_model = "paper"\n')
    assert cli.main(["sweep", str(config), "--out", str(tmp_path / "out"), "--workers", "1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["rodbreak: error: sweep config: point 1 (compression=1.5): compression must be in [0, 1], "
                   "got 1.5"]
    assert not (tmp_path / "out" / "results.csv").exists()


def test_each_default_is_declared_once():
    from rodbreak.cli.settings import CASCADE_SETTINGS, RUN_SETTINGS
    from rodbreak.solvers.resources import CASCADE_WINDOW

    assert registry.CASCADE_WINDOW == CASCADE_WINDOW == 2e-3
    for name in ("duration", "cascade_window"):
        assert registry.default(name) == CASCADE_WINDOW and registry.setting(name).shown == "2 ms"
    assert CASCADE_SETTINGS["duration"] is registry.SETTINGS["duration"]
    assert RUN_SETTINGS["elements"] is registry.SETTINGS["n_elements"]
    assert registry.setting("end_distance").unit == "m" and registry.setting("twist").unit == "rad"
    from rodbreak.experiments.protocols import Quench, QuenchProtocol

    assert {k: QuenchProtocol.settings[k].default for k in ("lambda0", "v0", "lead_periods")} == \
        {k: getattr(Quench.__dataclass_fields__[k], "default") for k in ("lambda0", "v0", "lead_periods")}


# --- criteria ------------------------------------------------------------------------------
# A stress criterion defined only here, registered in the criteria table (rodbreak.model.criteria),
# compiled into the loop and run through rb.run_point and `rodbreak sweep` like the paper's three.


def whole_shear_stress_squared(kappa2, tw, E, mu, r):
    """Eq. 2's bending with the whole torsional shear: sigma^2 = E^2 r^2 kappa^2 / 4 + mu^2 r^2 tw^2 [Pa^2]."""
    return r * r * (0.25 * E * E * kappa2 + mu * mu * tw * tw)


WHOLE_SHEAR = criteria.Criterion("whole_shear", whole_shear_stress_squared, 1.0, None, "shear-weighted stress σ",
                                 "a criterion of the tests", "σ² = E² r² κ² / 4 + μ² r² θ'²")
TWISTED = {"protocol": "twist", "end_distance": 0.18, "twist": math.radians(200.0), **FAST}


@pytest.fixture
def whole_shear():
    """The test criterion, registered for one test and removed after it."""
    criteria.register_criterion(WHOLE_SHEAR)
    yield WHOLE_SHEAR
    criteria.unregister_criterion(WHOLE_SHEAR.name)


def _replayed_stress(criterion: str) -> float:
    """sigma_c [Pa] a replay at TWISTED (200 deg: the test criterion reaches sigma_c by twist alone at 255) finds for a criterion: the peak stress of its equilibrium."""
    from rodbreak.solvers import cascade

    eq = rb.equilibrium(rb.spaghetti(), 0.18, math.radians(200.0), n_elements=50)
    return float(cascade.joint_stresses(eq.rod, eq.boundary, eq.rod.material, criterion).max())


def test_a_registered_criterion_runs_through_run_point_and_sweep(whole_shear, tmp_path, capsys):
    ran = rb.run_point({**TWISTED, "criterion": "whole_shear"})
    paper = rb.run_point({**TWISTED, "criterion": "paper"})
    assert ran["sigma_c_pa"] == pytest.approx(_replayed_stress("whole_shear"), rel=1e-9)
    assert paper["sigma_c_pa"] == pytest.approx(_replayed_stress("paper"), rel=1e-9)
    assert ran["sigma_c_pa"] > 1.05 * paper["sigma_c_pa"]  # the twist counts twice as much here
    config = tmp_path / "sweep.toml"
    config.write_text('protocol = "twist"\n[grid]\ncriterion = ["paper", "whole_shear"]\n'
                      '[fixed]\nend_distance = "18 cm"\ntwist = "200 deg"\nfracture_model = "paper"\n'
                      'n_elements = 50\nduration = "0.2 ms"\nmin_fragment_length = "3 cm"\n')
    assert cli.main(["sweep", str(config), "--out", str(tmp_path / "out"), "--workers", "1", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["errors"] == 0
    import pandas as pd

    table = pd.read_csv(tmp_path / "out" / "results.csv")
    assert list(table["criterion"]) == ["paper", "whole_shear"]
    assert list(table["sigma_c_pa"]) == pytest.approx([paper["sigma_c_pa"], ran["sigma_c_pa"]], rel=1e-12)
    assert list(table["n_fragments"]) == [paper["n_fragments"], ran["n_fragments"]]


def test_rodbreak_run_takes_its_options_from_the_settings_table():
    import inspect

    from rodbreak.cli.experiment import RUN_OPTIONS, run
    from rodbreak.cli.settings import RUN_SETTINGS, option_name

    params = inspect.signature(run).parameters
    assert set(RUN_OPTIONS) == set(RUN_SETTINGS)  # every setting of the table is an option, once
    for name in RUN_OPTIONS:
        info = params[name.replace("-", "_")].default
        assert info.default is None and RUN_SETTINGS[name].help.split(",")[0] in info.help
    assert option_name("n_elements") == "elements" and option_name("cascade_window") == "cascade-window"
    assert "2 ms" in params["duration"].default.help  # the table's default, as --help shows it
