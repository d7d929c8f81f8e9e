"""imaging.pass_calls: a pass called through the address of its machine code does what a direct call does and
raises what it raises; the address is refused for a function that has no machine code of its own or returns
something; and the rasterizer's tile kernel calls its passes with the types their addresses are compiled for."""
from __future__ import annotations

import numba
import numpy as np
import pytest
from numba import typeof, types

import imaging.compiled as compiled
from imaging.pass_calls import call_pass, pass_address

JIT = not numba.config.DISABLE_JIT


def scale_range(arrays, k, box):
    """A pass: ``out[i] = values[i] * k`` for ``i`` in ``box``; raises for a negative ``k``, after writing."""
    out, values = arrays
    for i in range(box[0], box[1]):
        out[i] = values[i] * k
    if k < 0:
        raise ValueError("a negative factor")


def drive(address, arrays, k):
    """The pass at ``address`` over three overlapping ranges, each with its own factor."""
    for t in range(3):
        call_pass(address, (arrays, k + t, (t, t + 2)))


def test_a_pass_called_by_address_does_what_a_direct_call_does_and_raises_what_it_raises(monkeypatch, tmp_path):
    monkeypatch.setattr(numba.config, "CACHE_DIR", str(tmp_path))  # a fresh cache: this process compiles
    scale = compiled.inner_pass(scale_range)
    driver = compiled.entry(drive)
    values = np.linspace(-2.0, 3.0, 6)
    out = np.zeros(6)
    address = pass_address(scale, ((out, values), 1, (0, 2)))
    assert isinstance(address, int) if JIT else address is scale_range
    driver(address, (out, values), 1)
    expected = np.zeros(6)
    for t in range(3):
        scale_range((expected, values), 1 + t, (t, t + 2))
    np.testing.assert_array_equal(out, expected)
    assert out[3] == values[3] * 3 and out[4] == 0.0  # the last range wrote last, and only where it reached
    with pytest.raises(ValueError, match="a negative factor"):
        driver(address, (out, values), -5)
    assert out[0] == values[0] * -5  # the first call's writes, before it raised


@pytest.mark.skipif(not JIT, reason="with NUMBA_DISABLE_JIT=1 the address is the Python function")
def test_an_address_is_refused_for_a_function_without_machine_code_or_with_a_result(monkeypatch, tmp_path):
    monkeypatch.setattr(numba.config, "CACHE_DIR", str(tmp_path))

    def add_one(values, k):
        values[k] += 1.0

    def one_more(values, k):
        return values[k] + 1.0

    values = np.zeros(3)
    with pytest.raises(TypeError, match="add_one has no machine code of its own: compile it as an @inner_pass"):
        pass_address(compiled.inner(add_one), (values, 0))  # linked into callers only (final_module.LinkOnly)
    with pytest.raises(TypeError, match="one_more returns float64"):
        pass_address(compiled.inner_pass(one_more), (values, 0))
    assert pass_address(compiled.inner_pass(add_one), (values, 0)) != 0


@pytest.mark.skipif(not JIT, reason="with NUMBA_DISABLE_JIT=1 nothing is typed")
def test_the_tile_kernel_gives_each_function_it_calls_the_types_tile_kernel_arguments_gives():
    """``tiles.tile_kernel_arguments`` states the types of the tile kernel's calls apart from its code: the passes'
    addresses (``pass_addresses``) and ``Renderer.compile_tile_pass`` take them from there.  Here the tile kernel's
    body is typed afresh (an uncached copy) and each call's argument types are read from numba's typing: they
    must be those, or a pass would be called with arguments it was not compiled for."""
    from raster import tiles
    from raster.mesh import flat_mesh
    from raster.render import Renderer, RenderSettings

    texture = np.zeros((4, 4, 3), np.uint8)
    mesh = flat_mesh([(0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0)], [[0, 1, 2]],
                     uvs=[(0.0, 0.0), (1.0, 0.0), (0.0, 1.0)], texture=texture)
    _front, bundles, scratch = Renderer(mesh, RenderSettings(width=8, height=8))._empty_frame()
    expected = {name: tuple(typeof(value) for value in values)
                for name, values in tiles.tile_kernel_arguments(bundles, scratch).items()}
    driver = numba.njit(tiles.raster_tile_list.py_func)
    signature = tuple(typeof(value) for value in (np.zeros(0, np.int64), (0, 0), *bundles, scratch))
    driver.compile(signature)
    typed = driver.overloads[signature]
    calls = []
    for block in typed.type_annotation.blocks.values():
        for expression in block.find_exprs("call"):
            called = typed.type_annotation.typemap[expression.func.name]
            arguments = typed.type_annotation.calltypes[expression].args
            if isinstance(called, types.Dispatcher) and called.dispatcher.py_func.__module__ != "imaging.scalar":
                calls.append((called.dispatcher.py_func.__name__, arguments))  # (not a tile box's min)
            elif len(arguments) == 2 and isinstance(arguments[1], types.BaseTuple) and "call_pass" in str(called):
                calls.append(("call_pass", tuple(arguments[1].types)))
    assert [name for name, _ in calls] == ["clear_tile", "call_pass", "store_depth", "call_pass"]
    assert calls[0][1] == expected["clear_tile"] and calls[2][1] == expected["store_depth"]
    assert calls[1][1] == expected["visibility_pass"]
    assert calls[3][1] == expected["shading_pass"]


def _tiny_bundles(texture_filter: str):
    from raster.mesh import flat_mesh
    from raster.render import Renderer, RenderSettings

    texture = np.zeros((4, 4, 3), np.uint8)
    mesh = flat_mesh([(0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0)], [[0, 1, 2]],
                     uvs=[(0.0, 0.0), (1.0, 0.0), (0.0, 1.0)], texture=texture)
    _front, bundles, scratch = Renderer(mesh, RenderSettings(width=8, height=8,
                                                             texture_filter=texture_filter))._empty_frame()
    return bundles, scratch


@pytest.mark.skipif(not JIT, reason="with NUMBA_DISABLE_JIT=1 nothing is typed")
def test_shade_span_calls_filtered_texels_with_the_types_its_address_is_compiled_for():
    """``tiles.filtered_texels_arguments`` states the types of ``shade_span``'s call of the nearest and trilinear
    texel pass apart from its code.  The shading pass is typed afresh for the tile kernel's arguments, which gives
    the types of its ``shade_span`` call; ``shade_span`` typed afresh for those gives its ``call_pass``'s: they
    must be the stated ones, or the pass would be called with arguments it was not compiled for."""
    from raster import tiles

    bundles, scratch = _tiny_bundles("trilinear")
    shading_arguments = tiles.tile_kernel_arguments(bundles, scratch)["shading_pass"]
    shading = numba.njit(tiles.shading_pass.py_func)
    signature = tuple(typeof(value) for value in shading_arguments)
    shading.compile(signature)
    typed = shading.overloads[signature].type_annotation
    span_calls = [typed.calltypes[expression].args for block in typed.blocks.values()
                  for expression in block.find_exprs("call")
                  if isinstance(typed.typemap[expression.func.name], types.Dispatcher)
                  and typed.typemap[expression.func.name].dispatcher is tiles.shade_span]
    assert len(span_calls) == 1
    span = numba.njit(tiles.shade_span.py_func)
    span.compile(span_calls[0])
    typed_span = span.overloads[span_calls[0]].type_annotation
    pass_calls = [tuple(typed_span.calltypes[expression].args[1].types) for block in typed_span.blocks.values()
                  for expression in block.find_exprs("call") if "call_pass" in str(typed_span.typemap[expression.func.name])]
    _bins, geometry, _materials, sampler, _lighting, _frame = bundles
    expected = tuple(typeof(value) for value in tiles.filtered_texels_arguments(geometry, sampler, scratch[1]))
    assert pass_calls == [expected]


@pytest.mark.skipif(not JIT, reason="with NUMBA_DISABLE_JIT=1 there are no addresses")
def test_the_sampler_bundle_holds_the_filtered_texel_pass_only_for_the_filters_that_call_it():
    from raster import tiles

    for texture_filter in ("nearest", "trilinear"):
        bundles, scratch = _tiny_bundles(texture_filter)
        _bins, geometry, _materials, sampler, _lighting, _frame = bundles
        assert sampler[-1] == pass_address(tiles.filtered_texels, tiles.filtered_texels_arguments(geometry, sampler,
                                                                                                 scratch[1])) != 0
    bundles, _scratch = _tiny_bundles("bilinear")
    assert bundles[3][-1] == 0  # shade_span does not call it: nothing compiled for it
