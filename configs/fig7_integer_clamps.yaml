name: fig7_integer_clamps
title: "Upper critical phi0 with Eq. (7)'s bounds in integer arithmetic (i = 188..311, 688..811 at N = 1000; full ring)"
units: natural   # the panels' K_prime in K (1 K = 64, 20 K = 1280 at K = 64)
model: {N: 1000, K: 64, P: 0.01, twist: true, clamp_rule: integer}
solver: {symmetry: none}
panels:
  - id: K0
    kind: fixed_x
    key: K_prime_0
    model: {K_prime: 0}
    parameter: phi0
    X_points: 24
  - id: K64
    kind: fixed_x
    key: K_prime_64
    model: {K_prime: 1}
    parameter: phi0
    X_points: 24
  - id: K1280
    kind: fixed_x
    key: K_prime_1280
    model: {K_prime: 20}
    parameter: phi0
    X_points: 24
    p_max: 4.5
expect:
  - quantity: K_prime_0.fold_phi0
    value: 1.85
    tol: 0.011
    source: "Sec. III, Fig. 7(b): upper critical value 1.85 (K' = 0), the first necked grid value"
    tol_reason: "the paper's step 0.01 (it reports the first necked grid value, above the fold) plus rounding"
    applies_at: {N: 1000}
  - quantity: K_prime_64.fold_phi0
    value: 2.07
    tol: 0.011
    source: "Sec. III: critical value 2.07 (K' = K)"
    tol_reason: "as above"
    applies_at: {N: 1000}
  - quantity: K_prime_1280.fold_phi0
    value: 3.17
    tol: 0.011
    source: "Sec. III, Fig. 7(d): upper critical value 3.17 (K' = 1280)"
    tol_reason: "as above"
    applies_at: {N: 1000}
  - quantity: K_prime_64.release_phi0
    value: K_prime_64.release_theory
    tol: 1.0e-4
    source: "the release hardly depends on the clamp region (the held cells rotate rigidly about y): the closed form for mirror-symmetric cells still holds"
    tol_reason: "the closed form assumes mirror-symmetric cells; the off-centre clamps break that by one particle (difference ~5e-6)"
  - quantity: K_prime_64.release_phi0
    value: 1.515
    tol: 0.011
    source: "Sec. III: necked state maintained down to phi0 = 1.515 (K' = K)"
    tol_reason: "the paper's step"
    deviation: "the integer clamp bounds reproduce the paper's upper critical values within one step for K' = 0, K, 1280, but not the lower ones: the release stays just above pi/2 whatever the clamp region"
    applies_at: {N: 1000}
