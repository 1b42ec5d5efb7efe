name: fig4
title: "Fig. 4: the spheroidal membrane (K' = K): profiles at F = 0, 1, 2 and X(F) up and down"
units: natural   # F in the force scale K 2 pi R / N (1.59155 at the paper's N, K, P), X in X0 (2.157 here)
model: {N: 1000, K: 64, P: 0.01, K_prime: 64}
panels:
  - id: b_profiles
    kind: profiles
    parameter: F
    values: [0.0, 0.63, 1.26]   # F = 1.003, 2.005 at the paper's parameters
  - id: c_sweep
    kind: sweep
    parameter: F
    start: 0.0
    stop: 1.26
    step: 0.003
    back_to: 0.63
  - id: exact
    kind: fixed_x
    key: exact
    parameter: F
    X_min: 0.001
    X_points: 60
expect:
  - quantity: exact.subcritical
    value: 0
    tol: 0
    source: "Sec. II: 'X decreases to zero continuously. The bifurcation is supercritical' at K'' = 4 K sin^2(pi/N)"
    tol_reason: "a yes/no property"
    deviation: "it is weakly subcritical: F(X) along the fixed-X branch has an interior maximum (the fold, exact.fold_F) above the release threshold, a hysteresis loop of width exact.hysteresis_width ~ 0.028 with a jump from X ~ 0.17 to 0. At the paper's resolution in F this looks continuous."
    applies_at: {N: 1000, P: 0.01, K_prime/K: 1}
  - quantity: exact.fold_F
    value: upper_critical_F
    tol: 0.003
    tol_unit: F
    source: "our quasi-static sweep: the contact jump happens within one step above the exact fold"
    tol_reason: "one sweep step"
  - quantity: X_zero_F
    value: exact.fold_F
    tol: 0.003
    tol_unit: F
    source: "the first grid point where X = 0 lies within one step above the exact fold"
    tol_reason: "one sweep step"
  - quantity: exact.release_F
    value: lower_critical_F
    tol: 0.003
    tol_unit: F
    source: "our down sweep: the held state opens within one step below the exact release threshold"
    tol_reason: "one sweep step"
