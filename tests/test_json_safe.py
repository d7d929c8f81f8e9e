"""imaging.compare_report.json_safe: the one cleaner that makes results JSON-safe (pages, sweeps, experiments)."""
from __future__ import annotations

import json
import math

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from imaging.compare_report import json_safe


def test_non_finite_floats_become_json_values():
    assert json_safe(math.nan) is None
    assert json_safe(math.inf) == "inf" and json_safe(-math.inf) == "-inf"
    assert json_safe(np.float32("nan")) is None and json_safe(np.float64("-inf")) == "-inf"


def test_numpy_scalars_become_python_numbers_of_the_same_value():
    for value, kind in ((np.int64(2**40), int), (np.int8(-3), int), (np.uint16(65535), int),
                        (np.float32(0.25), float), (np.float64(1.5), float), (np.bool_(True), bool)):
        cleaned = json_safe(value)
        assert type(cleaned) is kind and cleaned == value


def test_nested_containers_are_cleaned_all_the_way_down():
    value = {"a": [math.inf, (np.int32(4), {"b": np.float64("nan")})], "c": np.array([[1.0, np.inf]]), "d": "inf"}
    cleaned = json_safe(value)
    assert cleaned == {"a": ["inf", [4, {"b": None}]], "c": [[1.0, "inf"]], "d": "inf"}
    assert type(cleaned["a"][1][0]) is int
    json.dumps(cleaned, allow_nan=False)  # strict JSON: no NaN/Infinity tokens


def test_json_ready_values_pass_unchanged():
    value = {"x": [1, 2.5, None, True, "text"], "y": {"z": -0.0}}
    assert json_safe(value) == value


leaves = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-2**62, 2**62),
                   st.floats(width=32).map(np.float32), st.integers(-2**31, 2**31 - 1).map(np.int64), st.none())
trees = st.recursive(leaves, lambda children: st.one_of(st.lists(children, max_size=4), st.tuples(children, children),
                                                        st.dictionaries(st.text(max_size=3), children, max_size=3)),
                     max_leaves=12)


@given(trees)
def test_any_nesting_dumps_as_strict_json_and_keeps_finite_numbers(tree):
    text = json.dumps(json_safe(tree), allow_nan=False)

    def finite_numbers(value):
        if isinstance(value, dict):
            return [number for item in value.values() for number in finite_numbers(item)]
        if isinstance(value, (list, tuple)):
            return [number for item in value for number in finite_numbers(item)]
        if isinstance(value, (int, float, np.generic)) and math.isfinite(float(value)):
            return [float(value)]
        return []

    assert finite_numbers(json.loads(text)) == finite_numbers(tree)
