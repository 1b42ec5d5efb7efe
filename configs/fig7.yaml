name: fig7
title: "Fig. 7: necking by twist for K' = 0 (sphere) and K' = 1280 (cylinder): profiles and X(phi0) with both critical values"
units: natural   # phi0 in rad, X in X0, the panels' K_prime in K (20 K = 1280 at K = 64)
model: {N: 1000, K: 64, P: 0.01, twist: true}
panels:
  - id: a_profiles_K0
    kind: profiles
    key: K_prime_0
    model: {K_prime: 0}
    parameter: phi0
    values: [0.0, 1.88]
  - id: b_loop_K0
    kind: sweep
    key: K_prime_0
    model: {K_prime: 0}
    parameter: phi0
    start: 1.0
    stop: 2.1
    step: 0.01
    back_to: 1.3
  - id: b_exact_K0
    kind: fixed_x
    key: K_prime_0
    model: {K_prime: 0}
    parameter: phi0
    X_min: 0.0025
    X_points: 40
  - id: c_profiles_K1280
    kind: profiles
    key: K_prime_1280
    model: {K_prime: 20}
    parameter: phi0
    values: [0.0, 3.2]
  - id: d_loop_K1280
    kind: sweep
    key: K_prime_1280
    model: {K_prime: 20}
    parameter: phi0
    start: 1.0
    stop: 3.4
    step: 0.01
    back_to: 1.2
  - id: d_exact_K1280
    kind: fixed_x
    key: K_prime_1280
    model: {K_prime: 20}
    parameter: phi0
    X_min: 0.01
    X_points: 40
    p_max: 4.5
expect:
  - quantity: K_prime_0.upper_critical_phi0
    value: 1.85
    tol: 0.01
    source: "Sec. III, Fig. 7(b): 'The upper critical value is 1.85' (K' = 0)"
    tol_reason: "the paper's apparent step in phi0, 0.01"
    deviation: "the exact fold of the open branch is 1.8330 (K_prime_0.fold_phi0), 0.017 below the paper: the neck closes at 1.84 in a converged quasi-static sweep. Eq. (7)'s bounds in integer arithmetic do not explain it: they break the mirror symmetry, and the full ring's open branch then folds already at 1.6377 (configs/fig7_integer_clamps.yaml)."
    applies_at: {N: 1000}
  - quantity: K_prime_0.fold_phi0
    value: K_prime_0.upper_critical_phi0
    tol: 0.01
    source: "our sweep: the neck closes within one step above the exact fold"
    tol_reason: "one sweep step"
  - quantity: K_prime_0.lower_critical_phi0
    value: 1.525
    tol: 0.01
    source: "Sec. III, Fig. 7(b): 'the lower critical value is 1.525' (K' = 0)"
    tol_reason: "one paper step"
    deviation: "the necked state opens at the exact release threshold K_prime_0.release_phi0 ~ 1.573 (just above pi/2, as for every K'); see the fig6 deviation and README"
    applies_at: {N: 1000}
  - quantity: K_prime_0.release_phi0
    value: K_prime_0.release_theory
    tol: 1.0e-8
    source: "closed form for the rigidly twisted necked state (see experiments/theory.py)"
    tol_reason: "polished to 1e-10 x force scale"
  - quantity: K_prime_1280.upper_critical_phi0
    value: 3.17
    tol: 0.01
    source: "Sec. III, Fig. 7(d): 'The upper critical value is 3.17' (K' = 1280)"
    tol_reason: "the paper's apparent step in phi0, 0.01"
    deviation: "the exact fold is 3.1496 (K_prime_1280.fold_phi0), 0.02 below the paper; the converged sweep closes the neck at 3.15. (The value 3.1614 reported earlier for Eq. (7)'s bounds in integer arithmetic came from a fixed-X construction that is not valid for those bounds: configs/fig7_integer_clamps.yaml.)"
    applies_at: {N: 1000}
  - quantity: K_prime_1280.fold_phi0
    value: K_prime_1280.upper_critical_phi0
    tol: 0.01
    source: "our sweep: the neck closes within one step above the exact fold"
    tol_reason: "one sweep step"
  - quantity: K_prime_1280.hysteresis_width
    value: K_prime_0.hysteresis_width
    relation: greater
    tol: 0.5
    source: "Sec. III: 'The parameter range of hysteresis increases with K'' (paper: 3.17 - 1.455 = 1.715 at K' = 1280 against 1.85 - 1.525 = 0.325 at K' = 0)"
    tol_reason: "the paper's widths differ by 1.39; we ask for more than 0.5 (exact widths: fold minus release)"
  - quantity: K_prime_1280.lower_critical_phi0
    value: 1.455
    tol: 0.01
    source: "Sec. III, Fig. 7(d): 'the lower critical value is 1.455' (K' = 1280)"
    tol_reason: "one paper step"
    deviation: "the necked state opens at the exact release threshold K_prime_1280.release_phi0 ~ 1.579 (just above pi/2); see the fig6 deviation and README"
    applies_at: {N: 1000}
  - quantity: K_prime_1280.release_phi0
    value: K_prime_1280.release_theory
    tol: 1.0e-8
    source: "closed form for the rigidly twisted necked state (see experiments/theory.py)"
    tol_reason: "polished to 1e-10 x force scale"
