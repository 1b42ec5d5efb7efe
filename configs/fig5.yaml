name: fig5
title: "Fig. 5: twisting the spheroid (K' = K): profiles (r_i, y_i) and the neck closing at the upper critical angle"
units: natural   # phi0 in rad (already natural: it does not change under P or K, K' scaled together), X in X0
model: {N: 1000, K: 64, P: 0.01, K_prime: 64, twist: true}
panels:
  - id: b_profiles
    kind: profiles
    parameter: phi0
    values: [0.0, 1.26, 2.06]
  - id: c_necked
    kind: profiles
    parameter: phi0
    values: [0.0, 2.14]
  - id: sweep
    kind: sweep
    parameter: phi0
    start: 0.0
    stop: 2.3
    step: 0.01
  - id: exact
    kind: fixed_x
    key: exact
    parameter: phi0
    X_points: 30
expect:
  - quantity: upper_critical_phi0
    value: 2.07
    tol: 0.01
    source: "Sec. III: 'The radius X ... becomes zero at the critical value phi0c ... The critical value is 2.07.'"
    tol_reason: "the paper's apparent step in phi0 is 0.01; ours is the last open grid point before the neck closes"
    applies_at: {N: 1000, K_prime/K: 1}
  - quantity: exact.fold_phi0
    value: upper_critical_phi0
    tol: 0.01
    source: "our sweep: the neck closes within one step (0.01) above the exact fold"
    tol_reason: "one sweep step"
  - quantity: profiles.2.14.held
    value: 1
    tol: 0
    source: "Fig. 5(c): 'A neck structure of width 0 appears at y = 0' at phi0 = 2.14"
    tol_reason: "yes/no"
    applies_at: {N: 1000, K_prime/K: 1}
  - quantity: profiles.2.06.held
    value: 0
    tol: 0
    source: "Fig. 5(b): the profile at phi0 = 2.06 is still open (the neck closes above it)"
    tol_reason: "yes/no"
    applies_at: {N: 1000, K_prime/K: 1}
