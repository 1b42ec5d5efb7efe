name: fig7_integer_clamps
title: "Eq. (7)'s bounds in integer arithmetic (i = 188..311, 688..811 at N = 1000; full ring): the open branch folds early"
units: natural   # the panels' K_prime in K (1 K = 64 at K = 64)
model: {N: 1000, K: 64, P: 0.01, twist: true, clamp_rule: integer}
solver: {symmetry: none}
# The integer bounds shift the clamp regions by one particle and break the mirror symmetry: the
# fixed-X construction then pins the forced pair against a force (~2% of the force scale), its
# 'stationary branch' is not made of steady states and the fixed-X study reports no fold (null,
# with that reason). The folds here are the pseudo-arclength continuation's, in the full ring.
panels:
  - id: K0
    kind: continuation
    key: K_prime_0
    model: {K_prime: 0}
    parameter: phi0
    ds_max: 0.1
  - id: K64
    kind: continuation
    key: K_prime_64
    model: {K_prime: 1}
    parameter: phi0
    ds_max: 0.1
expect:
  - quantity: K_prime_0.fold_phi0
    value: 1.85
    tol: 0.011
    source: "Sec. III, Fig. 7(b): upper critical value 1.85 (K' = 0), the first necked grid value"
    tol_reason: "the paper's step 0.01 plus rounding"
    deviation: "with the integer bounds the mirror symmetry is broken and the symmetric branch's full-space instability becomes a fold of the open branch at 1.6377 (X = 1.97, far from necked; a quasi-static full-ring sweep is stable up to 1.636 and leaves the branch after it). The values 1.8399, 2.0719, 3.1614 reported earlier for these bounds came from the fixed-X construction, whose states are not steady states here."
    applies_at: {N: 1000}
  - quantity: K_prime_64.fold_phi0
    value: 2.07
    tol: 0.011
    source: "Sec. III: critical value 2.07 (K' = K)"
    tol_reason: "as above"
    deviation: "as for K' = 0: the open branch of the full ring with integer bounds folds at 1.7226 (X = 1.31), below the full-space instability of the symmetric branch (1.78, fig6)"
    applies_at: {N: 1000}
  - quantity: K_prime_64.release_phi0
    value: 1.5738050536
    tol: 1.0e-4
    source: "the release hardly depends on the clamp region (the held cells rotate rigidly about y): the closed form for the centred, mirror-symmetric clamps (fig6's release_theory)"
    tol_reason: "the off-centre clamps break the symmetry by one particle (difference ~5e-6)"
    applies_at: {N: 1000}
  - quantity: K_prime_64.release_phi0
    value: 1.515
    tol: 0.011
    source: "Sec. III: necked state maintained down to phi0 = 1.515 (K' = K)"
    tol_reason: "the paper's step"
    deviation: "the release stays just above pi/2 whatever the clamp region"
    applies_at: {N: 1000}
