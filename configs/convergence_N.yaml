name: convergence_N
title: "Convergence in N of the critical values (constriction: F_c / (N P / 2 pi); twist: phi0_c, K' = K), N = 8 mod 16"
units: natural   # N values are counts in every unit; the twist panel's K_prime in K
model: {N: 1000, K: 64, P: 0.01}
panels:
  - id: constriction
    kind: critical_vs
    key: constriction
    parameter: N
    driven: F
    values: [248, 504, 1000, 2008, 4008]
  - id: twist
    kind: critical_vs
    key: twist
    model: {K_prime: 1, twist: true}
    parameter: N
    driven: phi0
    values: [248, 504, 1000, 2008, 4008]
expect:
  - quantity: constriction.lower_F_over_NP_2pi_limit
    value: 1.0
    tol: 1.0e-3
    source: "Eq. (5): F_c -> N P / (2 pi) as N -> infinity (release = P cot(2 pi/N) + P = N P/(2 pi) (1 + 2 pi/N + O(1/N^2)))"
    tol_reason: "the fit a + b/N + c/N^2 over N = 248..4008 extrapolates to ~1e-4"
  - quantity: constriction.lower_F_over_NP_2pi_fit.1
    value: 6.2832
    tol: 0.01
    source: "the same expansion: the 1/N coefficient of F_rel / (N P / 2 pi) is 2 pi (the contact particle's own pressure P)"
    tol_reason: "fit of five points; the O(1/N^2) term is -(2 pi)^2/3"
  - quantity: twist.lower_phi0_limit
    value: 1.5707963
    tol: 1.0e-4
    source: "the closed-form release (experiments/theory.py): the axis-pressure correction to cos(phi0) = 0 vanishes like 1/N, so the release angle tends to pi/2"
    tol_reason: "fit of five points in 1/N; the N = 4000 value is 1.57154"
  - quantity: twist.upper_phi0_limit
    value: twist.critical_vs_N.4.upper
    tol: 0.005
    source: "the twist fold converges like 1/N at a fixed phase of the clamp regions (N = 8 mod 16): the fitted limit lies within b/N ~ 0.0025 of the N = 4008 value"
    tol_reason: "twice the fitted 1/N term at N = 4008"
