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
