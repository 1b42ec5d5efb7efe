name: fig1
title: "Fig. 1: the circle of Eq. (1) and its radius R(P) against Eq. (3)  (N = 1000, K = 64)"
units: natural   # P values as multiples of model.P (0.2 P = 0.002 at the paper's P = 0.01)
model: {N: 1000, K: 64, P: 0.01}
panels:
  - id: radius
    kind: radius_vs_P
    P: [0.2, 0.4, 0.6, 0.8, 1.0, 1.5, 2.0]
expect:
  - quantity: max_relative_error
    value: 0.0
    tol: 1.0e-8
    source: "Eq. (3): R = P / (4 K sin^2(phi/2)) is the exact lattice equilibrium"
    tol_reason: "steady state polished to 1e-10 x force scale; the radius then agrees to ~1e-11"
  - quantity: radius.0.6
    value: radius_continuum.0.6
    tol: 1.0e-4
    source: "Eq. (3), the paper's approximation P N^2 / (4 K pi^2) (dashed line of Fig. 1b)"
    tol_reason: "the approximation sin(x) ~ x errs by (pi/N)^2/3 = 3.3e-6 relative, i.e. 7.8e-6 at R = 2.37"
    applies_at: {N: 1000}
  - quantity: radius.1
    value: 3.9578
    tol: 1.0e-3
    source: "Eq. (3) evaluated at N = 1000, K = 64, P = 0.01 (R = 3.9578)"
    tol_reason: "four decimals quoted"
    applies_at: {N: 1000, P/K: 0.00015625}
