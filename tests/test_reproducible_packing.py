"""Same input, same result, with or without the packing cache: a packing read back from the cache is
the packing that was made, to the last bit, and the run settled from it is the same run.

(The failure this guards against: ``ParticleShape`` centres the discs it is given, and centring
discs that are already centred moves their offsets by a rounding-sized centroid; a packing read
back rebuilt its shape that way, and the quick model 3 ran out 951 m from the cache against 1098 m
fresh.)
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pydem_edu.bodies.shapes import ParticleShape
from pydem_edu.errors import InputError, InputFileError
from pydem_edu.packing.redf import Packing
from pydem_edu.scenarios.avalanche import AvalancheScenario, pack, prepare

#: the quick model 3 (C particles three times the paper's size: the case that differed) in a small box
SMALL_MODEL3 = {"box_length": 40.0, "box_thickness": 9.0, "max_settle_time": 1.0}


def test_a_run_from_a_cached_packing_is_the_run_from_a_fresh_one(tmp_path):
    scenario = AvalancheScenario.from_preset("model3", quick=True, **SMALL_MODEL3)
    said: list[str] = []
    fresh = pack(scenario, cache_dir=tmp_path, log=said.append)
    cached = pack(scenario, cache_dir=tmp_path, log=said.append)
    assert "saved" in said[0] and "read" in said[1], said  # the console says which
    assert cached.shape == fresh.shape and cached.shape.discs == fresh.shape.discs
    settled_fresh, settled_cached = prepare(scenario, fresh), prepare(scenario, cached)
    assert settled_fresh.sim.step_count == settled_cached.sim.step_count
    for name in ("position", "velocity", "angle", "angular_velocity"):
        np.testing.assert_array_equal(getattr(settled_cached.sim.bodies, name), getattr(settled_fresh.sim.bodies, name),
                                      err_msg=name)


@settings(max_examples=60, deadline=None)
@given(kind=st.sampled_from(["clump", "cluster"]),
       discs=st.lists(st.tuples(st.floats(-3.0, 3.0), st.floats(-3.0, 3.0), st.floats(0.05, 2.0)), min_size=2, max_size=5),
       scale=st.floats(0.1, 10.0))
def test_a_shape_rebuilt_from_its_own_discs_is_the_same_shape(kind, discs, scale):
    """``from_centred_discs`` keeps the discs of a shape bit for bit, for any shape and size (the
    avalanche scenarios scale the paper's shapes by ``particle_scale``)."""
    shape = ParticleShape(kind, tuple(discs))
    scaled = ParticleShape(kind, tuple((x * scale, y * scale, r * scale) for x, y, r in shape.discs))
    for original in (shape, scaled):
        assert ParticleShape.from_centred_discs(original.kind, original.discs).discs == original.discs


def test_from_centred_discs_refuses_discs_that_are_not_centred():
    with pytest.raises(InputError, match="do not lie about their centroid"):
        ParticleShape.from_centred_discs("cluster", ((0.0, 0.0, 0.3), (0.525, 0.0, 0.225)))


def _packing() -> Packing:
    shape = ParticleShape("cluster", ((0.0, 0.0, 0.9), (1.575, 0.0, 0.675)))  # the quick C particle, centred here
    rng = np.random.default_rng(3)
    return Packing(shape, np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 5.0], [0.0, 5.0]]), rng.uniform(0.7, 1.3, 5),
                   rng.uniform(0.0, 5.0, (5, 2)), rng.uniform(0.0, 6.0, 5), 0.24, 0.25, 12.5, [1.0, 2.0, 3.0, 4.0],
                   3.125, [{"scale_factor": 1.0}], 400, 1.5)


def test_a_packing_file_reads_back_bit_for_bit(tmp_path):
    packing = _packing()
    packing.save(tmp_path / "p.npz")
    read = Packing.load(tmp_path / "p.npz")
    assert read.shape.discs == packing.shape.discs
    for name in ("polygon", "scales", "positions", "angles"):
        np.testing.assert_array_equal(getattr(read, name), getattr(packing, name))
    assert read.summary() == packing.summary()
    assert not [p for p in tmp_path.iterdir() if p.name != "p.npz"]  # no temporary file left


@pytest.mark.parametrize("damage", ["truncated", "bit flipped", "empty", "not a zip"])
def test_a_damaged_packing_file_is_refused_naming_it(tmp_path, damage):
    path = tmp_path / "p.npz"
    _packing().save(path)
    data = bytearray(path.read_bytes())
    if damage == "truncated":
        data = data[: len(data) // 2]
    elif damage == "bit flipped":  # inside the positions' bytes: a zip's CRC or the packing's checksum says so
        offset = data.find(np.float64(_packing().positions[2, 1]).tobytes())
        data[offset + 3] ^= 0x10
    elif damage == "empty":
        data = bytearray()
    else:
        data = bytearray(b"hello, this is not a packing\n")
    path.write_bytes(bytes(data))
    with pytest.raises(InputFileError, match=str(path).replace(".", r"\.")):
        Packing.load(path)


def test_a_damaged_cache_entry_is_packed_again_and_said_so(tmp_path):
    scenario = AvalancheScenario.from_preset("model3", quick=True, **SMALL_MODEL3)
    fresh = pack(scenario, cache_dir=tmp_path)
    (entry,) = tmp_path.glob("packing-C-*.npz")
    entry.write_bytes(entry.read_bytes()[:100])
    said: list[str] = []
    again = pack(scenario, cache_dir=tmp_path, log=said.append)
    assert "packing again" in said[0] and "saved" in said[1]
    np.testing.assert_array_equal(again.positions, fresh.positions)
