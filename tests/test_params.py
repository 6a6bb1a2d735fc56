"""Parameters: defaults are Table 2, TOML round trip, merging, and every field's validation."""

from __future__ import annotations

import dataclasses
import math
import tomllib
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aquawalk.errors import DataError, ParameterError
from aquawalk.params import Params, Section, load_params
from aquawalk.params.base import _item_type, field_spec


def _all_fields(section: Section, prefix: str = "") -> list[tuple[str, Section, dataclasses.Field]]:  # type: ignore[type-arg]
    out = []
    for f in dataclasses.fields(section):
        v = getattr(section, f.name)
        if isinstance(v, Section):
            out.extend(_all_fields(v))
        else:
            out.append((f"{section.SECTION}.{f.name}", section, f))
    return out


ALL_FIELDS = [item for f in dataclasses.fields(Params) for item in _all_fields(getattr(Params(), f.name))]


def test_defaults_are_table_2() -> None:
    p = Params()
    assert p.body.com_height == 0.7
    assert p.body.quadratic_damping == 134.4
    assert p.body.linear_damping == 18.6
    assert p.body.mass == 4.0
    assert p.body.added_mass == 4.2
    assert p.fluid.gravity == 9.8
    assert p.body.buoyancy_factor == 0.7
    assert p.mpc.prediction_horizon == 90
    assert p.mpc.control_horizon == 20
    assert p.mpc.linearization_speed == 0.02
    assert p.body.friction == 0.8
    assert p.fluid.density == 1000.0


def test_preview_keys_are_the_specified_ones() -> None:
    pv = Params().preview
    assert (pv.dt, pv.preview_steps, pv.q_error, pv.q_state, pv.r) == (0.01, 160, 1.0, (0.0, 0.0, 0.0), 1e-6)


def test_default_toml_round_trips() -> None:
    text = Params().to_toml()
    assert Params.from_mapping(tomllib.loads(text)) == Params()


def test_partial_file_merges_over_defaults(tmp_path: Path) -> None:
    f = tmp_path / "p.toml"
    f.write_text("[body]\nmass = 3\n")
    p = load_params(f)
    assert p.body.mass == 3.0 and isinstance(p.body.mass, float)
    assert p.body.added_mass == 4.2
    assert p.mpc == Params().mpc


def test_unknown_key_and_section_are_named(tmp_path: Path) -> None:
    with pytest.raises(ParameterError, match=r"body\.mas = 1: unknown key"):
        Params.from_mapping({"body": {"mas": 1}})
    with pytest.raises(ParameterError, match=r"bdy .*unknown section"):
        Params.from_mapping({"bdy": {"mass": 1}})


def test_bad_toml_is_a_data_error(tmp_path: Path) -> None:
    f = tmp_path / "p.toml"
    f.write_text("[body\nmass = 3\n")
    with pytest.raises(DataError, match="invalid TOML"):
        load_params(f)
    with pytest.raises(DataError, match="cannot read"):
        load_params(tmp_path / "missing.toml")


def test_control_horizon_at_most_prediction_horizon() -> None:
    with pytest.raises(
        ParameterError, match=r"mpc\.control_horizon = 91: must be <= mpc\.prediction_horizon"
    ):
        Params().with_overrides(mpc={"control_horizon": 91})


def test_buoyancy_factor_message() -> None:
    with pytest.raises(ParameterError) as err:
        Params().with_overrides(body={"buoyancy_factor": -0.2})
    assert str(err.value) == "body.buoyancy_factor = -0.2: must be in [1e-06, 1]"
    assert isinstance(err.value, ValueError)


def _bad_values(sp) -> list[object]:  # type: ignore[no-untyped-def]
    bad: list[object] = [math.nan, "text", True]
    if sp.low is not None:
        bad.append(sp.low if sp.low_open else sp.low - 1.0)
    if sp.high is not None:
        bad.append(sp.high if sp.high_open else sp.high + 1.0)
    return bad


@pytest.mark.parametrize(("name", "section", "field"), ALL_FIELDS, ids=[n for n, _, _ in ALL_FIELDS])
def test_every_field_rejects_bad_values_by_name(name: str, section: Section, field) -> None:  # type: ignore[no-untyped-def]
    sp = field_spec(field)
    default = getattr(section, field.name)
    if isinstance(default, str):
        bad_values: list[object] = [1.0, "not-a-choice"] if sp.choices else [1.0]
    elif isinstance(default, tuple) and _item_type(field.type) is str:  # a list of names
        bad_values = ["text", [1.0], [""]]
    elif isinstance(default, tuple):
        bad_values = ["text", [math.nan] * max(len(default), 1), [*default, 0.0] if sp.length else ["x"]]
    elif isinstance(default, bool):
        bad_values = [1, "yes"]
    else:
        bad_values = _bad_values(sp)
        if isinstance(default, int):
            bad_values.append(float(default) + 0.5)
    for bad in bad_values:
        with pytest.raises(ParameterError) as err:
            dataclasses.replace(section, **{field.name: bad})
        assert str(err.value).startswith(name), (name, bad, str(err.value))


@settings(max_examples=60, deadline=None)
@given(
    lam=st.floats(min_value=1e-6, max_value=1.0),
    m=st.floats(min_value=0.01, max_value=1e3),
    added=st.floats(min_value=0.0, max_value=1e3),
)
def test_valid_body_values_are_accepted_and_kept(lam: float, m: float, added: float) -> None:
    p = Params().with_overrides(body={"buoyancy_factor": lam, "mass": m, "added_mass": added})
    assert (p.body.buoyancy_factor, p.body.mass, p.body.added_mass) == (lam, m, added)


@settings(max_examples=60, deadline=None)
@given(lam=st.one_of(st.floats(max_value=1e-6, exclude_max=True), st.floats(min_value=1.0, exclude_min=True)))
def test_buoyancy_out_of_range_is_rejected(lam: float) -> None:
    with pytest.raises(ParameterError, match=r"^body\.buoyancy_factor"):
        Params().with_overrides(body={"buoyancy_factor": lam})


@pytest.mark.parametrize(("name", "section", "field"), ALL_FIELDS, ids=[n for n, _, _ in ALL_FIELDS])
def test_every_number_has_a_lower_and_an_upper_bound(name: str, section: Section, field) -> None:  # type: ignore[no-untyped-def]
    """Every number a user can give is bounded on both sides, and its default lies inside."""
    sp = field_spec(field)
    default = getattr(section, field.name)
    if isinstance(default, bool | str) or (isinstance(default, tuple) and _item_type(field.type) is str):
        return
    assert sp.low is not None and sp.high is not None, f"{name}: declare both low= and high="
    assert sp.low < sp.high, name
    values = default if isinstance(default, tuple) else (default,)
    assert all(sp.contains(float(v)) for v in values), name


def test_params_are_frozen() -> None:
    p = Params()
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.body.mass = 1.0  # type: ignore[misc]
