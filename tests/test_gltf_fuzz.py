"""Files from elsewhere never crash the loader: mutated real files are refused with a ValueError naming the file
and the field, or they load and walk without NaN; and hand-broken files name exactly what is wrong."""

from __future__ import annotations

import json
import re
import struct
import time

import numpy as np
import pytest

import ecs_loco
from tests import gltf_fuzz, rigs
from tests.test_gltf_import import MODELS

#: A file of a few kilobytes is refused or loaded well within this (the issue's bound for a slow load).
CASE_SECONDS = 5.0


def _run(bases, seeds, tmp_path):
    outcomes = [gltf_fuzz.run_case(bases[k % len(bases)], seed, tmp_path) for k, seed in enumerate(seeds)]
    crashes = [o for o in outcomes if o.result not in ("loaded", "refused")]
    assert not crashes, gltf_fuzz.table(outcomes)
    for o in outcomes:
        assert o.seconds < CASE_SECONDS, f"{o.base}#{o.seed} {o.kind} ({o.detail}) took {o.seconds:.1f} s"
        if o.result == "refused":
            # The message starts with the file it is about.
            assert re.match(rf".*{o.base}_{o.seed}\.(glb|gltf): ", o.message), o.message
    return outcomes


def test_mutated_rigs_are_refused_with_a_value_error_or_load_and_walk_without_nan(tmp_path):
    outcomes = _run(gltf_fuzz.rig_bases(tmp_path), range(45), tmp_path)
    # The mutations reach past the container: some files still load, most structural ones are refused by field.
    assert any(o.result == "loaded" for o in outcomes)
    named = [o for o in outcomes if o.result == "refused" and re.search(r"\w+\[\d+\]", o.message)]
    assert len(named) >= len(outcomes) // 2


@pytest.mark.slow
def test_hundreds_of_mutated_rigs_and_shared_models_never_crash_the_loader(tmp_path):
    bases = gltf_fuzz.rig_bases(tmp_path) + gltf_fuzz.model_bases(MODELS)
    outcomes = _run(bases, range(1000, 1200), tmp_path)
    assert {o.kind for o in outcomes} >= {"accessor", "node_tree", "skin", "animation", "truncate", "huge_count"}


# ---------------------------------------------------------------- hand-broken files, exact messages


def _spider(tmp_path, edit, name="broken.glb", animated=True):
    """The test spider (with a clip) written, its JSON edited by ``edit(doc, blob) -> blob | None``, and rewritten."""
    times = np.linspace(0.0, 1.0, 5)
    wiggle = {"Body": (times, np.array([0.0, 0.5, 0.0]) + np.outer(np.sin(times * 6.28), [0.0, 0.03, 0.0]))}
    src = rigs.write_rig(tmp_path / "src.glb", rigs.spider(legs_per_side=2, bones=3),
                         animation=wiggle if animated else None)
    doc, blob, glb = gltf_fuzz.split(src.read_bytes())
    out = edit(doc, blob)
    path = tmp_path / name
    path.write_bytes(gltf_fuzz.pack(doc, blob if out is None else out, glb))
    return path


def _refused(path, pattern):
    start = time.perf_counter()
    with pytest.raises(ValueError, match=pattern):
        ecs_loco.load_gltf(path)
    return time.perf_counter() - start


def _body_children(doc):
    return next(nd for nd in doc["nodes"] if nd.get("name") == "Body")["children"]


def test_node_trees_with_cycles_self_parents_two_parents_or_missing_children_are_refused_by_field(tmp_path):
    def cycle(doc, blob):
        leaf = next(i for i, nd in enumerate(doc["nodes"]) if nd.get("name") == "LegL0_3")
        doc["nodes"][leaf]["children"] = [0]

    _refused(_spider(tmp_path, cycle), r"broken\.glb: nodes\[\d+\]\.children: close a cycle in the node tree "
                                     r"\((\d+ -> )+\d+\)")

    def self_parent(doc, blob):
        doc["nodes"][1]["children"].append(1)

    _refused(_spider(tmp_path, self_parent), r"nodes\[1\]\.children\[\d+\]: node 1 is its own child")

    def two_parents(doc, blob):
        doc["nodes"][0]["children"].append(_body_children(doc)[0])

    _refused(_spider(tmp_path, two_parents), r"nodes\[1\]\.children\[\d+\]: node \d+ already has parent 0: ")

    def out_of_range(doc, blob):
        doc["nodes"][2]["children"] = [999]

    _refused(_spider(tmp_path, out_of_range), r"nodes\[2\]\.children\[0\]: 999 is not an index into nodes")


def test_skins_with_bad_joints_or_inverse_bind_matrices_are_refused_by_field(tmp_path):
    def joint_out_of_range(doc, blob):
        doc["skins"][0]["joints"][3] = 500

    _refused(_spider(tmp_path, joint_out_of_range), r"skins\[0\]\.joints\[3\]: 500 is not an index into nodes")

    def ibm_count(doc, blob):
        doc["skins"][0]["joints"].pop()

    _refused(_spider(tmp_path, ibm_count), r"skins\[0\]\.inverseBindMatrices: accessor \d+ has \d+ elements, need \d+")

    def ibm_type(doc, blob):
        doc["skins"][0]["inverseBindMatrices"] = doc["meshes"][0]["primitives"][0]["attributes"]["POSITION"]

    _refused(_spider(tmp_path, ibm_type), r"skins\[0\]\.inverseBindMatrices: accessor 0 is float32 VEC3; this needs MAT4")


def test_animations_with_backward_times_unknown_paths_or_bad_samplers_are_refused_by_field(tmp_path):
    def backwards(doc, blob):
        acc = doc["accessors"][doc["animations"][0]["samplers"][0]["input"]]
        view = doc["bufferViews"][acc["bufferView"]]
        out = bytearray(blob)
        out[view["byteOffset"] : view["byteOffset"] + 20] = np.array([0, 0.5, 0.25, 0.75, 1], np.float32).tobytes()
        return bytes(out)

    _refused(_spider(tmp_path, backwards), r"animations\[0\]\.samplers\[0\]\.input: key times go backwards at key 2 "
                                           r"\(0\.5 s, then 0\.25 s\)")

    def path(doc, blob):
        doc["animations"][0]["channels"][0]["target"]["path"] = "wobble"

    _refused(_spider(tmp_path, path), r"animations\[0\]\.channels\[0\]\.target\.path: 'wobble' is not one of")

    def sampler(doc, blob):
        doc["animations"][0]["channels"][0]["sampler"] = 7

    _refused(_spider(tmp_path, sampler), r"animations\[0\]\.channels\[0\]\.sampler: 7 is not an index into "
                                         r"animations\[0\]\.samplers \(1 of them\)")

    def output_count(doc, blob):
        doc["animations"][0]["samplers"][0]["interpolation"] = "CUBICSPLINE"

    _refused(_spider(tmp_path, output_count), r"animations\[0\]\.samplers\[0\]\.output: accessor \d+ has 5 elements, "
                                              r"need 15")


def test_huge_counts_are_refused_against_the_real_data_before_anything_is_allocated(tmp_path):
    def huge_in_view(doc, blob):
        doc["accessors"][0]["count"] = 2**40

    seconds = _refused(_spider(tmp_path, huge_in_view), r"accessors\[0\]\.count: 1099511627776 elements of 12 bytes "
                                                        r"from byte 0 need \d+ bytes of bufferViews\[0\], which has \d+")
    assert seconds < 1.0

    def huge_without_view(doc, blob):
        doc["accessors"][1]["count"] = 2**40
        del doc["accessors"][1]["bufferView"]

    seconds = _refused(_spider(tmp_path, huge_without_view), r"accessors\[1\]\.count: 1099511627776 elements without "
                                                             r"a buffer view would fill")
    assert seconds < 1.0

    def sparse_index(doc, blob):
        doc["accessors"][0]["sparse"] = {"count": 1, "indices": {"bufferView": 4, "componentType": 5125},
                                         "values": {"bufferView": 0}}

    # View 4 holds the inverse bind matrices: their first float read as an index is far past the positions.
    _refused(_spider(tmp_path, sparse_index), r"accessors\[0\]\.sparse\.indices: holds index \d+, but there are "
                                              r"\d+ elements")

    def stride(doc, blob):
        doc["bufferViews"][0]["byteStride"] = 4

    _refused(_spider(tmp_path, stride), r"bufferViews\[0\]\.byteStride: 4 is shorter than the 12-byte elements of "
                                        r"accessors\[0\]")


def test_cut_or_broken_containers_and_json_are_refused_saying_where(tmp_path):
    src = rigs.write_rig(tmp_path / "src.glb", rigs.spider(legs_per_side=2, bones=3))
    data = src.read_bytes()
    cut = tmp_path / "cut.glb"
    cut.write_bytes(data[:500])
    _refused(cut, r"cut\.glb: not a readable glTF file: the \.glb header says \d+ bytes, the file has 500")
    patched = bytearray(data[:3000])
    patched[8:12] = struct.pack("<I", 3000)
    cut.write_bytes(bytes(patched))
    _refused(cut, r"cut\.glb: not a readable glTF file: chunk at byte \d+ says \d+ bytes, only \d+ follow")
    text = tmp_path / "broken.gltf"
    text.write_text('{"asset": {"version": "2.0"},\n "nodes": [{"name": "a"}, ]}')
    _refused(text, r"broken\.gltf: not a readable glTF file: broken JSON at line 2 column")
    deep = tmp_path / "deep.gltf"
    deep.write_text('{"asset": {"version": "2.0"}, "extras": ' + "[" * 100_000 + "]" * 100_000 + "}")
    _refused(deep, r"deep\.gltf: not a readable glTF file: JSON nested too deep")


def test_buffers_may_only_come_from_the_models_folder_or_a_data_uri(tmp_path):
    src = rigs.write_rig(tmp_path / "side.gltf", rigs.spider(legs_per_side=2, bones=3), fmt="gltf+bin")
    doc = json.loads(src.read_text())
    for uri, pattern in (("/etc/passwd", "is not a relative file name"), ("https://example.com/a.bin",
                                                                         "is not a relative file name"),
                         ("../outside.bin", "points outside the model's folder"),
                         ("data:application/octet-stream;base64,@@@@", "data URI that is not base64")):
        doc["buffers"][0]["uri"] = uri
        src.write_text(json.dumps(doc))
        _refused(src, rf"side\.gltf: buffers\[0\]\.uri.*{re.escape(pattern)}")


def test_a_long_chain_of_nodes_loads_in_time_proportional_to_its_length(tmp_path):
    def chain(n):
        def edit(doc, blob):
            first = len(doc["nodes"])
            doc["nodes"] += [{"name": f"Chain{k}", "translation": [0.0, 0.001, 0.0],
                              "children": [first + k + 1] if k + 1 < n else []} for k in range(n)]
            next(nd for nd in doc["nodes"] if nd.get("name") == "Head")["children"].append(first)
        return _spider(tmp_path, edit, name=f"chain{n}.glb", animated=False)

    def load(path):
        start = time.perf_counter()
        spec = ecs_loco.load_gltf(path)
        return time.perf_counter() - start, spec

    load(chain(10))
    small, _ = load(chain(250))
    big, spec = load(chain(4000))
    assert len(spec.limbs) == 4
    # Sixteen times the nodes: well under the 256x a quadratic walk of the tree would take.
    assert big < 40.0 * max(small, 0.02), (small, big)


def test_an_animation_that_would_resample_into_too_many_matrices_is_refused_before_it_is_sampled(tmp_path):
    from ecs_loco.gltf import validate
    from ecs_loco.gltf.tuning import SetupTuning

    # The reader's guard counts what set-up will allocate at its default rate.
    assert validate.RESAMPLE_RATE == SetupTuning().clip_rate

    def far_apart_keys_over_many_nodes(doc, blob):
        acc = doc["accessors"][doc["animations"][0]["samplers"][0]["input"]]
        view = doc["bufferViews"][acc["bufferView"]]
        out = bytearray(blob)
        out[view["byteOffset"] : view["byteOffset"] + 20] = np.array([0, 1, 2, 3, 590], np.float32).tobytes()
        doc["nodes"] += [{"name": f"Prop{k}"} for k in range(2000)]
        return bytes(out)

    seconds = _refused(_spider(tmp_path, far_apart_keys_over_many_nodes),
                       r"animations\[0\]: 590 s with 5 distinct key times over 2024 nodes would resample into")
    assert seconds < 2.0


def test_optional_fields_written_as_null_read_as_absent(tmp_path):
    def nulls(doc, blob):
        for nd in doc["nodes"]:
            nd.setdefault("children", None)
            nd["rotation"] = None
        for a in doc["accessors"]:
            a["byteOffset"] = None
        doc["animations"][0]["samplers"][0]["interpolation"] = None
        doc["samplers"] = None

    spec = ecs_loco.load_gltf(_spider(tmp_path, nulls))
    assert len(spec.limbs) == 4 and set(spec.clips) == {"Wiggle"}
