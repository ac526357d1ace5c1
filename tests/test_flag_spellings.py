"""One set of plant flags for every command (issue 43, item 5): ``train`` takes
``--plant/--gamma LO:HI/--B-nu/--beta`` as ``fit``, ``certify`` and ``roa`` do, and ``roa`` sweeps
a comma list ``--gamma 3,4``; the old spellings ``train --family/--gamma-range/--nu-range`` and
``roa --gammas`` keep working for one release, each with a deprecation message naming the new flag."""

from __future__ import annotations

import json

import pytest

from workbench import plants
from workbench.cli import build_parser, main
from workbench.commands.operator import _train_data_flags
from workbench.errors import InputError


def _train_flags(argv):
    return _train_data_flags(build_parser().parse_args(["train", "--out", "unused", *argv]))


@pytest.mark.parametrize("old, new, deprecated", [
    (["--gamma-range", "3:4", "--nu-range=-1:1"], ["--gamma", "3:4", "--B-nu", "1"],
     ["--gamma-range", "--nu-range"]),
    (["--family", "chebyshev", "--amplitude", "4"], ["--plant", "chebyshev", "--amplitude", "4"], ["--family"]),
    (["--family", "exponential:1,0.5,-1,1"], ["--plant", "exponential", "--a0", "1", "--a1", "0.5", "--lam0", "-1",
                                             "--lam1", "1"], ["--family"]),
    (["--family", "chebyshev:4:5"], ["--gamma", "4"], ["--family"]),
])
def test_train_old_and_new_spellings_name_the_same_data(old, new, deprecated, capsys):
    got_old = _train_flags(old)
    err_old = capsys.readouterr().err
    got_new = _train_flags(new)
    err_new = capsys.readouterr().err
    family_old, family_new = got_old[0], got_new[0]
    if family_old != "chebyshev":  # a fixed plant: the same plant, whichever way its spec is written
        assert plants.to_spec(plants.from_spec(family_old)) == family_new
    assert got_old[1:] == got_new[1:] and (family_old == "chebyshev") == (family_new == "chebyshev")
    for flag in deprecated:
        assert f"[deprecated] train {flag}" in err_old
    assert "deprecated" not in err_new


def test_train_defaults_are_the_papers_data_set(capsys):
    assert _train_flags([]) == ("chebyshev", (3.0, 8.0), 5.0, (-5.0, 5.0))
    assert _train_flags(["--B-nu", "2"])[3] == (-2.0, 2.0)
    spec = _train_flags(["--beta", "1+x*nu", "--B-nu", "0.5"])[0]
    assert plants.from_spec(spec).name == "expression"
    assert "deprecated" not in capsys.readouterr().err


@pytest.mark.parametrize("argv, names", [
    (["--gamma-range", "3:4", "--gamma", "3:4"], "--gamma-range"),
    (["--nu-range=-1:1", "--B-nu", "1"], "--nu-range"),
    (["--family", "exponential", "--plant", "exponential"], "--family"),
    (["--plant", "exponential", "--a0", "1:2"], "--a0"),
    (["--amplitude", "1:2"], "--amplitude"),
    (["--beta", "a*x", "--beta-param", "a=1:2"], "--beta-param a"),
    (["--gamma", "3,4"], "--gamma"),
])
def test_train_refuses_a_mix_or_a_range_it_cannot_draw(argv, names):
    with pytest.raises(InputError) as exc:
        _train_flags(argv)
    assert names in str(exc.value)


def test_train_end_to_end_both_spellings_draw_the_same_data(tmp_path, capsys):
    hashes = []
    for name, flags in (("old", ["--gamma-range", "3:4", "--nu-range=-1:1"]), ("new", ["--gamma", "3:4", "--B-nu", "1"])):
        assert main(["train", "--quick", "--no-cache", "--epochs", "1", "--out", str(tmp_path / name), *flags,
                     "--json"]) == 0
        cap = capsys.readouterr()
        hashes.append(json.loads(cap.out)["data_hash"])
        assert ("[deprecated]" in cap.err) == (name == "old")
    assert hashes[0] == hashes[1]


ROA = ["--controllers", "linear", "--n", "30", "--horizon", "2", "--rtol", "0.3", "--workers", "1", "--no-theory",
       "--json"]


def test_roa_gammas_and_gamma_list_sweep_the_same_plants(tmp_path, capsys):
    out = {}
    for name, flags in (("old", ["--gammas", "3,4"]), ("new", ["--gamma", "3,4"])):
        assert main(["roa", *flags, *ROA, "--results", str(tmp_path / f"{name}.jsonl")]) == 0
        cap = capsys.readouterr()
        out[name] = json.loads(cap.out)
        assert ("[deprecated] roa --gammas" in cap.err) == (name == "old")
        if name == "old":
            assert "--gamma G1,G2" in cap.err  # the message names the new flag
    assert out["old"]["plants"] == out["new"]["plants"] and len(out["new"]["plants"]) == 2
    assert [p["boundary"] for p in out["old"]["points"]] == [p["boundary"] for p in out["new"]["points"]]


def test_roa_list_of_a_beta_parameter(tmp_path, capsys):
    assert main(["roa", "--beta", "a*(1+x*nu)", "--beta-param", "a=1,2", *ROA,
                 "--results", str(tmp_path / "b.jsonl")]) == 0
    specs = json.loads(capsys.readouterr().out)["plants"]
    assert len(specs) == 2 and {dict(plants.from_spec(s).params)["a"] for s in specs} == {1.0, 2.0}


@pytest.mark.parametrize("argv, says", [
    (["roa", "--gamma", "3:4", *ROA], "range"),
    (["roa", "--gammas", "3,4", "--gamma", "5", *ROA], "--gammas"),
    (["roa", "--gamma", "3,4", "--amplitude", "1,2", *ROA], "one parameter may be a list"),
    (["kernel", "--gamma", "3,4"], "only `roa` takes one"),
])
def test_lists_and_ranges_are_refused_where_they_do_not_apply(argv, says, capsys, tmp_path):
    assert main([*argv, *(["--results", str(tmp_path / "r.jsonl")] if argv[0] == "roa" else [])]) == 3
    assert says in capsys.readouterr().err


@pytest.mark.parametrize("argv, names", [
    (["train", "--quick", "--gamma-range", "8:3"], "--gamma-range"),
    (["train", "--quick", "--family", "nope:1"], "--family"),
    (["train", "--quick", "--nu-range", "x:y"], "--nu-range"),
    (["roa", "--gammas", "a,b"], "--gammas"),
])
def test_a_bad_old_spelling_is_still_a_clear_error(argv, names, capsys, tmp_path):
    extra = ["--out", str(tmp_path / "t")] if argv[0] == "train" else ["--results", str(tmp_path / "r.jsonl")]
    assert main([*argv, *extra]) == 3
    err = capsys.readouterr().err.splitlines()
    assert err[0].startswith("[deprecated]") and names in err[-1] and len(err) == 2
