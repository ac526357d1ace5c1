#!/usr/bin/env bash
# The commands that made the certificates shipped next to the networks (run from the repo root).
set -euo pipefail
export OPENBLAS_NUM_THREADS=1
W=.venv/bin/workbench
# the paper's plant, full-kernel under the printed constants (and gain-only, which cannot pass printed)
$W certify models/chebyshev_g3_fullkernel --plant chebyshev --gamma 3 --B-nu 0.1 --approach both \
    --c 0.5:10:40 --variant printed --out models/chebyshev_g3_fullkernel/certificate_printed || true
# gain-only under the tightened constants (printed ε* ≈ 1e-326 is out of any float network's reach)
$W certify models/chebyshev_g3_fullkernel --plant chebyshev --gamma 3 --B-nu 0.1 --approach gain-only \
    --c 1:10:37 --variant tightened --out models/chebyshev_g3_fullkernel/certificate_tightened || true
# both approaches under Lemma S (docs/sharp_roa.md): eps* its threshold per c (any c > 0), and each PASS row's
# certified region for this network's error sum (99 s on the 2 cores: ~70 s of thresholds, 18 s of search)
$W certify models/chebyshev_g3_fullkernel --plant chebyshev --gamma 3 --B-nu 0.1 --approach both \
    --c 0.5:10:40 --variant sharp --out models/chebyshev_g3_fullkernel/certificate_sharp || true
# a plant with small bounds: both approaches under the printed constants
$W certify models/exponential_fullkernel --plant exponential --B-nu 0.1 --approach both \
    --c 0.5:10:40 --variant printed --out models/exponential_fullkernel/certificate_printed || true
# the paper's own network (ReLU, trained on the notebook's targets), judged under all three variants;
# --tight: refined past the (immediate) FAIL to upper ≤ 1.05 × lower, so each term's error is two-sided
for v in printed corrected tightened; do
  $W certify models/paper_notebook --plant chebyshev --gamma 3 --B-nu 0.1 --approach both \
      --c 1:10:37 --variant $v --max-seconds 300 --tight --out models/paper_notebook/certificate_$v || true
done
# one network per unit of γ for the plant family (issue 22), fitted by
#   workbench fit models/chebyshev_family_g3-4 --plant chebyshev --gamma 3:4 --B-nu 0.1 --seed 0
# (~6-20 min each; likewise 4:5, 5:6, 6:7, 7:8), and certified box by box for every γ of its unit,
# full-kernel under the printed constants, with the defaults of a family range: 600 s per box at most
# (no --max-seconds: an explicit one is the whole run's, shared by its boxes),
# the third-order Taylor form, the order-4 linear jet bounds and three spot checks inside every box
# (406, 356, 496, 407 and 1117 s, two at a time on the 2 cores)
for r in 3:4 4:5 5:6 6:7 7:8; do n=${r/:/-}
  $W certify models/chebyshev_family_g$n --plant chebyshev --gamma $r --boxes 4 --B-nu 0.1 --approach full-kernel \
      --c 0.5:10:40 --variant printed --out models/chebyshev_family_g$n/certificate_printed || true
done
# one network for the whole of [3, 8] (issue 22), fitted by
#   workbench fit models/chebyshev_family_g3-8 --plant chebyshev --gamma 3:8 --B-nu 0.1 --seed 0 \
#       --widths 128 128 --trunk-widths 64 64 --p 40 --branch-scale 0.5
# (979 s), certified in two halves of five boxes of width 0.5 each (two processes side by side)
for r in 3:5.5 5.5:8; do n=${r/:/-}
  $W certify models/chebyshev_family_g3-8 --plant chebyshev --gamma $r --boxes 5 --B-nu 0.1 --approach full-kernel \
      --c 0.5:10:40 --variant printed --out models/chebyshev_family_g3-8/certificate_printed_g$n || true
done
