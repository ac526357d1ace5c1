"""Finished family boxes are kept and an interrupted run resumes from them (issue 40, item 4)."""

from __future__ import annotations

import json

import pytest

from workbench.certify import box_store
from workbench.certify import family as fam_mod
from workbench.certify.recipe import Budget
from workbench.errors import InputError
from workbench.operator.family import FamilyRange

EXP = "models/exponential_fullkernel"  # fitted at a0 = 1: wrong over a0 ∈ [1.4, 1.6], each box FAILs at once
RANGE = FamilyRange("exponential", "a0", 1.4, 1.6, (("a1", 0.5), ("lam0", -1.0), ("lam1", 1.0)))


def _run(store, **kw):
    args = dict(boxes=2, approaches=("full-kernel",), cs=(1.0,), budget=Budget(60.0, 300), progress=None, spot_checks=0,
                boxes_path=store)
    return fam_mod.certify_family(EXP, RANGE, 0.1, **(args | kw))


def _fake_certify(calls):
    """certify's stand-in: a box's certificate as the store keeps it (verdict, sums, provenance),
    made at once, so the resume logic runs in the default suite (the real boxes: the slow test)."""
    def fake(model, plant, B_nu, approaches, cs, variant, *, budget, recipe, box, progress, seed, arithmetic):
        calls.append(box.parameters)
        lo, hi = box.parameters["a0"]
        return box_store.StoredBox({"verdict": "FAIL", "sums": {"full-kernel": {"lower": hi, "upper": 2 * hi}},
                                    "command_inputs": {"budget": budget.to_json(), "recipe": None},
                                    "model_sha256": "x", "range": [lo, hi]})
    return fake


def test_the_store_resumes_an_interrupted_run_with_the_finished_boxes(tmp_path, monkeypatch):
    store = tmp_path / "fam.boxes.jsonl"
    calls = []
    monkeypatch.setattr(fam_mod, "certify", _fake_certify(calls))

    def stop_at_second(i, n, lo, hi):
        if i == 1:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        _run(store, on_box=stop_at_second)
    assert calls == [{"a0": (1.4, 1.5)}] and len(store.read_text().splitlines()) == 1
    cert = _run(store)
    assert cert.reused == 1 and calls[1:] == [{"a0": (1.5, 1.6)}]  # only the unfinished box again
    assert [b.certificate.to_json()["range"] for b in cert.boxes] == [[1.4, 1.5], [1.5, 1.6]]
    again = _run(store)
    assert again.reused == 2 and len(calls) == 2  # everything from the store
    _run(store, cs=(1.0, 2.0))  # other inputs: certified again
    assert len(calls) == 4


@pytest.mark.slow  # ~25 s on a cold clone: two real box certifications (the logic: the test above)
def test_an_interrupted_family_run_resumes_with_the_finished_boxes_reused(tmp_path, monkeypatch):
    store = tmp_path / "fam.boxes.jsonl"

    def stop_at_second(i, n, lo, hi):
        if i == 1:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        _run(store, on_box=stop_at_second)
    lines = store.read_text().splitlines()
    assert len(lines) == 1 and json.loads(lines[0])["certificate"]["verdict"] == "FAIL"  # box 1 kept
    calls = []
    real = fam_mod.certify

    def counting(*a, **k):
        calls.append(k["box"].parameters)
        return real(*a, **k)

    monkeypatch.setattr(fam_mod, "certify", counting)
    cert = _run(store)
    assert cert.reused == 1 and calls == [{"a0": (1.5, 1.6)}]  # only the second box was certified
    assert [str(b.verdict) for b in cert.boxes] == ["FAIL", "FAIL"] and str(cert.verdict) == "FAIL"
    obj = cert.to_json()
    assert obj["boxes"][0]["certificate"] == json.loads(lines[0])["certificate"]
    assert len(store.read_text().splitlines()) == 2
    # other inputs, another key: a box is reused only for the same inputs
    base = dict(identity="id", lo=1.4, hi=1.5, box_json={"route": "enclosed"}, B_nu=0.1, approaches=["full-kernel"],
                cs=[1.0], variant="printed", arithmetic="exact", recipe=None, budget=Budget(2.0), seed=0)
    k0 = box_store.box_key(**base)
    for change in ({"cs": [1.0, 2.0]}, {"identity": "other"}, {"arithmetic": "float32"}, {"hi": 1.6},
                   {"budget": Budget(3.0)}, {"B_nu": 0.2}):
        assert box_store.box_key(**(base | change)) != k0, change


def test_a_cut_line_is_skipped_and_another_version_is_refused(tmp_path):
    store = tmp_path / "s.jsonl"
    store.write_text(json.dumps({"version": 1, "key": "k", "certificate": {"verdict": "PASS", "sums": {}}}) + "\n"
                     + '{"version": 1, "key": "half')
    got = box_store.load(store)
    assert list(got) == ["k"] and str(got["k"].verdict) == "PASS"
    store.write_text(json.dumps({"version": 7, "key": "k", "certificate": {}}) + "\n")
    with pytest.raises(InputError, match="version 7"):
        box_store.load(store)
