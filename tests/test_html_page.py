"""The pages' building blocks: embedded data that cannot close its element, escaping, chart ticks and scales."""
from __future__ import annotations

import json
import math
import re

import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from tweenlab.html.page import HtmlReportError, ImageSources, as_number, embed_json, fmt, inline_markdown
from tweenlab.html.svg import MARGIN_TOP, VIEW_HEIGHT, MARGIN_BOTTOM, Series, line_chart, nice_ticks


@given(st.recursive(st.one_of(st.text(), st.integers(), st.floats(allow_nan=False, allow_infinity=False), st.none()),
                    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(), inner, max_size=4),
                    max_leaves=12))
def test_embedded_json_reads_back_and_never_closes_its_element(value):
    element = embed_json("data", value)
    inner = re.fullmatch(r'<script type="application/json" id="data">(.*)</script>', element, re.S).group(1)
    assert "<" not in inner and ">" not in inner  # no "</script>" or "<!--" can appear
    assert json.loads(inner) == value


def test_reading_markdown_is_escaped_then_formatted():
    html = inline_markdown("**What** `a<b` & <script>")
    assert html == "<strong>What</strong> <code>a&lt;b</code> &amp; &lt;script&gt;"


def test_results_numbers():
    assert as_number("inf") == math.inf and as_number(None) is None and as_number(True) is None
    assert fmt("inf") == "inf" and fmt(None) == "-" and fmt(1.23456, 2) == "1.23" and fmt(0.00001234, 3) == "1.23e-05"


@given(st.floats(-1e6, 1e6), st.floats(1e-6, 1e6))
def test_ticks_cover_the_range_with_equal_round_steps(low, span):
    # A chart's range is never a millionth of its values' size; below that the ticks' own rounding shows.
    assume(span >= 1e-4 * max(1.0, abs(low)))
    high = low + span
    ticks = nice_ticks(low, high)
    assert ticks[0] <= low + 1e-9 * max(1.0, abs(low)) and ticks[-1] >= high - 1e-9 * max(1.0, abs(high))
    steps = [b - a for a, b in zip(ticks, ticks[1:])]
    assert 2 <= len(ticks) <= 12
    assert max(steps) - min(steps) <= 1e-6 * max(steps)
    mantissa = steps[0] / 10 ** math.floor(math.log10(steps[0]))
    assert any(math.isclose(mantissa, nice, rel_tol=1e-6) for nice in (1, 2, 2.5, 5, 10))


def test_chart_maps_larger_values_higher_and_leaves_out_infinities():
    series = [Series("a", [(0.0, 1.0, "a0"), (1.0, 3.0, "a1"), (2.0, math.inf, "a2")], 0)]
    svg = line_chart(series, "c", "title", "x", "y", [(0.0, "0"), (1.0, "1"), (2.0, "2")])
    circles = re.findall(r'data-value="([^"]+)" cx="([^"]+)" cy="([^"]+)"', svg)
    assert [float(value) for value, _, _ in circles] == [1.0, 3.0]
    (_, x0, y0), (_, x1, y1) = circles
    assert float(x1) > float(x0) and float(y1) < float(y0)
    assert MARGIN_TOP <= float(y1) < float(y0) <= VIEW_HEIGHT - MARGIN_BOTTOM
    assert "a: 1 point not finite, not drawn (a2)" in svg


def test_image_sources_stay_inside_the_folder(tmp_path):
    (tmp_path / "a.png").write_bytes(b"\x89PNG\r\n\x1a\n")
    sources = ImageSources(tmp_path)
    assert sources.src("a.png") == "a.png"
    assert ImageSources(tmp_path, inline=True).src("a.png").startswith("data:image/png;base64,")
    for bad in ("../a.png", str(tmp_path / "a.png"), "b.png"):
        with pytest.raises(HtmlReportError):
            sources.src(bad)
