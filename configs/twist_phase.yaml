name: twist_phase
title: "Necking by twist: upper (fold) and lower (release) critical phi0 versus K'/K from 0 to 20"
units: natural   # K' values as multiples of K (64), phi0 in rad
model: {N: 1000, K: 64, P: 0.01, twist: true}
panels:
  - id: phase
    kind: critical_vs
    parameter: K_prime
    driven: phi0
    values: [0, 0.5, 1, 2, 3, 4, 6, 8, 12, 16, 20]
    p_max: 4.5
  - id: fold_curve
    kind: fold_curve
    key: fold_curve
    units: absolute   # K' in its own units (the curve's range and grid), phi0 in rad
    parameter: phi0
    second: K_prime
    range: [0, 1280]
    p_max: 4.5
    grid: [0, 32, 64, 128, 192, 256, 384, 512, 768, 1024, 1280]
    branch_point: true
    branch_point_check: [64, 1280]
  - id: branch_point
    kind: branch_point
    key: branch_point
    units: absolute
    model: {K_prime: 64}
    parameter: phi0
    p_max: 3.14159265
expect:
  - quantity: critical_vs_K_prime.2.upper
    value: 2.07
    tol: 0.01
    source: "Sec. III: upper critical phi0 = 2.07 at K' = K"
    tol_reason: "one paper step"
    applies_at: {N: 1000}
  - quantity: critical_vs_K_prime.10.width
    value: critical_vs_K_prime.0.width
    relation: greater
    tol: 1.0
    source: "Sec. III: 'The parameter range of hysteresis increases with K'' (paper: 0.325 at K' = 0, 1.715 at K' = 1280)"
    tol_reason: "the paper's widths differ by 1.39; we ask for more than 1.0"
  - quantity: critical_vs_K_prime.10.upper
    value: critical_vs_K_prime.0.upper
    relation: greater
    tol: 1.0
    source: "Sec. III: 'the upper critical value increases with K'' (paper: 1.85 -> 3.17)"
    tol_reason: "the paper's values differ by 1.32; we ask for more than 1.0"
  - quantity: fold_curve.grid_max_difference
    value: 0
    tol: 1.0e-8
    source: "the twist fold continued in K' (extended system; the clamps follow each K''s F = 0 spheroid) against the grid of one-parameter folds (critical_vs) at every grid K'"
    tol_reason: "two exact methods; both converge to ~1e-10"
  - quantity: fold_curve.grid_consistent
    value: 1
    tol: 0.0
    source: "the curve spans the grid: a fold at every K' from 0 to 1280"
    tol_reason: "a flag"
  - quantity: fold_curve.branch_point_check_max_difference
    value: 0
    tol: 1.0e-8
    source: "the branch point continued in K' against branch points located on one-parameter continuations at K' = 64 and 1280"
    tol_reason: "two exact methods"
  - quantity: branch_point.branch_point_phi0
    value: fold_curve.branch_point_check.0.curve
    tol: 1.0e-8
    source: "the branch_point panel at K' = K against the branch-point curve at K' = 64"
    tol_reason: "two exact methods"
  - quantity: branch_point.branch_point_confirmed_by.difference
    value: 0
    tol: 1.0e-6
    source: "the extended system against Brent on the sector's leading eigenvalue along the branch"
    tol_reason: "the panel requires 1e-6 (confirm_tol); both are exact to ~1e-10"
  - quantity: branch_point.branch_point_phi0
    value: critical_vs_K_prime.2.upper
    relation: less
    tol: 0.2
    source: "README (fig6): the open branch at K' = K loses full-space stability at phi0 ~ 1.78, before its fold 2.061"
    tol_reason: "a sign with margin: the branch point lies 0.29 below the fold"
  - quantity: branch_point.branch_point_degenerate
    value: 1
    tol: 0.0
    source: "the sectors (-1, 1) and (-1, -1) are isospectral on the twisted branch: both eigenvalues vanish at the point"
    tol_reason: "a flag"
  - quantity: branch_point.a2
    value: 0
    relation: less
    tol: 0.0
    source: "the bifurcating branch bends back towards smaller phi0, where the symmetric branch is stable: subcritical (branch_point.bifurcation)"
    tol_reason: "a sign"
