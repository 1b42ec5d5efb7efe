name: fig6
title: "Fig. 6: necking by twist (K' = K): X(phi0) stable and unstable, v(X) at phi0 = 1.51, 1.88, the hysteresis loop"
units: natural   # phi0 in rad, X in X0 (the scan: 0.005 X0 .. 0.98 X0, extended until the fold is bracketed)
model: {N: 1000, K: 64, P: 0.01, K_prime: 64, twist: true}
panels:
  - id: ab_fixed_x
    kind: fixed_x
    parameter: phi0
    curves: [1.51, 1.88]
    X_points: 31
  - id: c_loop
    kind: sweep
    parameter: phi0
    start: 1.5
    stop: 2.3
    step: 0.01
    back_to: 1.3
    stability: true
  - id: continuation
    kind: continuation
    key: continuation
    parameter: phi0
    ds_max: 0.1
    compare_at: [1.88, 1.98]
expect:
  - quantity: upper_critical_phi0
    value: 2.07
    tol: 0.01
    source: "Sec. III: 'A discontinuous transition appears at phi0 ~ 2.07' (Fig. 6a, 6c)"
    tol_reason: "the paper's apparent step in phi0, 0.01; ours is the last open grid point of the loop's up leg"
    applies_at: {N: 1000, K_prime/K: 1}
  - quantity: fold_phi0
    value: 2.07
    tol: 0.01
    source: "Sec. III, phi0 ~ 2.07: the fold of the open branch (where stable and unstable branches of Fig. 6a meet)"
    tol_reason: "one paper step; our fold is exact (Brent on max phi0*(X))"
    applies_at: {N: 1000, K_prime/K: 1}
  - quantity: fold_phi0
    value: upper_critical_phi0
    tol: 0.01
    source: "our loop: the neck closes within one step above the exact fold"
    tol_reason: "one sweep step"
  - quantity: lower_critical_phi0
    value: 1.515
    tol: 0.01
    source: "Sec. III: 'the necking structure is maintained stably for 1.515 < phi0 < 2.06, when phi0 is decreased'"
    tol_reason: "one paper step (0.01)"
    deviation: "under the contact rule (held while the net force on the pair points inward) the necked state opens at release_phi0 = 1.5738, just above pi/2, and the loop's first open point is 1.57. The held branch is an exact rigid rotation of the untwisted held cells, so the outward force 2 K x_2 cos(phi0) + P (...) changes sign near pi/2 whatever the clamp region; no static release rule on this branch can hold the neck down to 1.515 (see README, known deviations)."
    applies_at: {N: 1000, K_prime/K: 1}
  - quantity: release_phi0
    value: release_theory
    tol: 1.0e-8
    source: "closed form for the rigidly twisted necked state: 2 K x_2 cos(phi0) + P y_2 / sqrt(y_2^2 + x_2^2 sin^2 phi0) = 0"
    tol_reason: "x_2, y_2 from the untwisted held state, polished to 1e-10 x force scale"
  - quantity: release_phi0
    value: lower_critical_phi0
    tol: 0.01
    source: "our loop: the neck opens within one step below the exact release threshold"
    tol_reason: "one sweep step"
  - quantity: zeros.1.88.1
    value: X_up.1.88
    tol: 1.0e-6
    source: "Fig. 6b: the right zero of v(X) at phi0 = 1.88 is the stable state, i.e. the loop's state at 1.88"
    tol_reason: "two independent computations (fixed-X root and quasi-static sweep), each converged to 1e-10 x force scale"
  - quantity: zeros.1.51.0
    value: X_up.1.51
    tol: 1.0e-6
    source: "Fig. 6b: 'there is only one stable solution at phi0 = 1.51': the single zero is the loop's state at 1.51"
    tol_reason: "as above"
  - quantity: continuation.fold_phi0
    value: fold_phi0
    tol: 1.0e-6
    source: "independent methods: the continuation's fold equals the maximum of phi0*(X) from the fixed-X scan"
    tol_reason: "both converge to ~1e-9"
  - quantity: continuation.X_at.1.88
    value: X_up.1.88
    tol: 1.0e-8
    source: "the continuation's stable branch equals the loop's state at phi0 = 1.88"
    tol_reason: "both polished to round-off"
  - quantity: continuation.X_at.1.98
    value: X_up.1.98
    tol: 1.0e-8
    source: "the continuation's stable branch equals the loop's state at phi0 = 1.98 (near the fold)"
    tol_reason: "both polished to round-off; near the fold dX/dphi0 is large, which this checks"
  - quantity: continuation.X_unstable_at.1.88
    value: zeros.1.88.0
    tol: 1.0e-8
    source: "the continuation's unstable branch equals the unstable (left) zero of v(X) at phi0 = 1.88 (Fig. 6b, the plus marks of Fig. 6a)"
    tol_reason: "both polished to round-off"
