"""``python -m proofs_numeric [--quick] [--json] [--only MODULE ...]``: run the claim checks.

Prints a table on stdout (or, with ``--json``, exactly one JSON object with a ``claims``
list).  Exit code, over the claims inside their hypotheses: 0 every one holds, 1 some
fails (a conclusion "violated", or a proof step: "step fails"), 2 some is undecided (and
none fails), 3 bad arguments, 4 internal error.  Findings (checks outside the hypotheses,
``"inside_hypotheses": false``) are reported but do not count.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

from workbench.verdict import EXIT_INTERNAL, EXIT_USAGE

from . import MODULES, overall, overall_word, run_all


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # exit 3 (bad input), one line on stderr
        print(f"python -m proofs_numeric: {message}", file=sys.stderr)
        raise SystemExit(EXIT_USAGE)


def cell(text) -> str:
    """A Markdown table cell: '|' escaped, newlines flattened."""
    return str(text).replace("|", "\\|").replace("\n", " ")


def main(argv=None) -> int:
    ap = _Parser(prog="python -m proofs_numeric")
    ap.add_argument("--quick", action="store_true", help="fewer plants and samples (CI, ≤ 2 min)")
    ap.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    short = [m.rsplit(".", 1)[1] for m in MODULES]
    ap.add_argument("--only", nargs="+", choices=short, metavar="MODULE", help=f"run only these: {', '.join(short)}")
    try:
        args = ap.parse_args(argv)
    except SystemExit as e:
        if e.code in (0, None):
            return 0
        return EXIT_USAGE
    modules = [f"proofs_numeric.{m}" for m in args.only] if args.only else None
    t0 = time.perf_counter()
    try:
        claims = run_all(args.quick, modules)
    except KeyboardInterrupt:
        return 130
    except Exception:  # an internal error, not a verdict
        import traceback

        traceback.print_exc()
        print("python -m proofs_numeric: internal error (please report)", file=sys.stderr)
        return EXIT_INTERNAL
    verdict = overall(claims)
    if args.json:
        print(json.dumps({"verdict": overall_word(claims), "quick": args.quick,
                          "seconds": round(time.perf_counter() - t0, 2),
                          "claims": [c.to_json() for c in claims]}))
    else:
        print("| id | lemma | evaluated | role | objects | cases | inside hyp. | verdict | tightness | worst at | samples |")
        print("|---|---|---|---|---|---|---|---|---|---|---|")
        for c in claims:
            t = f"{c.tightness:.4g}" + (" (attained)" if c.attained else "")
            w = ", ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in c.worst_at.items())
            print(f"| {cell(c.id or c.label)} | {cell(c.lemma)} | {c.evaluated} | {c.role} | {cell(c.plants)} | "
                  f"{c.cases} | {'yes' if c.inside_hypotheses else 'no'} | {c.word} | {t} | {cell(w)} | {c.samples} |")
        print(f"overall: {overall_word(claims)} ({time.perf_counter() - t0:.1f} s)", file=sys.stderr)
    return verdict.exit_code


if __name__ == "__main__":
    sys.exit(main())
