name: fig1
title: "Fig. 1: the circle of Eq. (1) and its radius R(P) against Eq. (3)  (N = 1000, K = 64)"
model: {N: 1000, K: 64, P: 0.006}
panels:
  - id: radius
    kind: radius_vs_P
    P: [0.002, 0.004, 0.006, 0.008, 0.01, 0.015, 0.02]
expect:
  - quantity: max_relative_error
    value: 0.0
    tol: 1.0e-8
    source: "Eq. (3): R = P / (4 K sin^2(phi/2)) is the exact lattice equilibrium"
    tol_reason: "steady state polished to 1e-10 x force scale; the radius then agrees to ~1e-11"
  - quantity: radius.0.006
    value: radius_continuum.0.006
    tol: 1.0e-4
    source: "Eq. (3), the paper's approximation P N^2 / (4 K pi^2) (dashed line of Fig. 1b)"
    tol_reason: "the approximation sin(x) ~ x errs by (pi/N)^2/3 = 3.3e-6 relative, i.e. 7.8e-6 at R = 2.37"
  - quantity: radius.0.01
    value: 3.9578
    tol: 1.0e-3
    source: "Eq. (3) evaluated at N = 1000, K = 64, P = 0.01 (R = 3.9578)"
    tol_reason: "four decimals quoted"
