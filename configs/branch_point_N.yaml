name: branch_point_N
title: "Convergence in N of the twist's symmetry-breaking branch point (K' = K, N = 8 mod 16): where the open branch loses full-space stability, subcritically"
model: {N: 1000, K: 64, P: 0.01, K_prime: 64, twist: true}
panels:
  - id: N504
    kind: branch_point
    key: N504
    model: {N: 504}
    parameter: phi0
    p_max: 3.14159265
  - id: N1000
    kind: branch_point
    key: N1000
    parameter: phi0
    p_max: 3.14159265
  - id: N2008
    kind: branch_point
    key: N2008
    model: {N: 2008}
    parameter: phi0
    p_max: 3.14159265
expect:
  - quantity: N504.branch_point_confirmed_by.difference
    value: 0
    tol: 1.0e-6
    source: "N = 504: the extended system against Brent on the sector's leading eigenvalue along the branch"
    tol_reason: "the panel requires 1e-6; both are exact to ~1e-10"
  - quantity: N504.branch_point_degenerate
    value: 1
    tol: 0.0
    source: "N = 504: the isospectral sectors (-1, 1) and (-1, -1) vanish together"
    tol_reason: "a flag"
  - quantity: N504.a2
    value: 0
    relation: less
    tol: 0.0
    source: "N = 504: subcritical (the bifurcating branch bends back to smaller phi0, where the symmetric branch is stable)"
    tol_reason: "a sign"
  - quantity: N1000.branch_point_confirmed_by.difference
    value: 0
    tol: 1.0e-6
    source: "N = 1000: the extended system against Brent on the sector's leading eigenvalue along the branch"
    tol_reason: "the panel requires 1e-6; both are exact to ~1e-10"
  - quantity: N1000.branch_point_degenerate
    value: 1
    tol: 0.0
    source: "N = 1000: the isospectral sectors (-1, 1) and (-1, -1) vanish together"
    tol_reason: "a flag"
  - quantity: N1000.a2
    value: 0
    relation: less
    tol: 0.0
    source: "N = 1000: subcritical (the bifurcating branch bends back to smaller phi0, where the symmetric branch is stable)"
    tol_reason: "a sign"
  - quantity: N2008.branch_point_confirmed_by.difference
    value: 0
    tol: 1.0e-6
    source: "N = 2008: the extended system against Brent on the sector's leading eigenvalue along the branch"
    tol_reason: "the panel requires 1e-6; both are exact to ~1e-10"
  - quantity: N2008.branch_point_degenerate
    value: 1
    tol: 0.0
    source: "N = 2008: the isospectral sectors (-1, 1) and (-1, -1) vanish together"
    tol_reason: "a flag"
  - quantity: N2008.a2
    value: 0
    relation: less
    tol: 0.0
    source: "N = 2008: subcritical (the bifurcating branch bends back to smaller phi0, where the symmetric branch is stable)"
    tol_reason: "a sign"
  - quantity: N1000.branch_point_phi0
    value: N504.branch_point_phi0
    tol: 1.0e-3
    source: "convergence like 1/N: phi0* = 1.7744306, 1.7750846, 1.7754124 at N = 504, 1000, 2008 (fit a + b/N: a = 1.77574, b = -0.658)"
    tol_reason: "the 1/N term between N = 504 and 1000: |b| (1/504 - 1/1000) = 6.5e-4"
  - quantity: N2008.branch_point_phi0
    value: N1000.branch_point_phi0
    tol: 5.0e-4
    source: "the difference halves when N doubles (1/N convergence)"
    tol_reason: "|b| (1/1000 - 1/2008) = 3.3e-4, half the previous difference"
  - quantity: N1000.branch_point_phi0
    value: 1.7750846506
    tol: 1.0e-8
    source: "the onset of the leading full-space rate on the continuation's labels (continue_model full_space, Brent on the chord) at N = 1000"
    tol_reason: "that onset's Brent stops at 1e-6 of a chord (~1e-9 here)"
