name: fig3
title: "Fig. 3: the fixed-X condition (K'' = 0, P = 0.01): v(X) at F = 1.02, 1.05 force scales (1.623, 1.671; the paper's 1.62, 1.67) and the subcritical branches X(F)"
units: natural   # F in the force scale K 2 pi R / N (1.59155 at the paper's N, K, P), X in X0 (= R = 3.958)
model: {N: 1000, K: 64, P: 0.01}
panels:
  - id: fixed_x
    kind: fixed_x
    parameter: F
    curves: [1.02, 1.05]     # between the release (1.0063) and the fold (1.0613) at every N >= 400
    X_min: 0.00125
    X_max: 0.76
    X_points: 60
  - id: sweep
    kind: sweep
    parameter: F
    start: 0.94              # below the fold at every N: the sweep starts on the open branch
    stop: 1.1
    step: 0.0025
    back_to: 0.97
  - id: continuation
    kind: continuation
    key: continuation
    parameter: F
    compare_at: [1.02, 1.05]
expect:
  - quantity: fold_F
    value: 1.685
    tol: 0.005
    source: "Sec. II: the one-cell state becomes unstable at F = 1.685 (Fig. 2b); Fig. 3b: the branches meet there"
    tol_reason: "one paper step (0.005); our fold is exact (Brent on the maximum of F(X), xatol 1e-8)"
    applies_at: {N: 1000, P: 0.01, K_prime/K: 0}
  - quantity: fold_F
    value: upper_critical_F
    tol: 0.0025
    tol_unit: F
    source: "our own quasi-static sweep: the fold lies within one step above the last stable grid point"
    tol_reason: "one sweep step"
  - quantity: release_F
    value: release_theory
    tol: 1.0e-8
    source: "closed form P (cot(2 pi/N) + 1): Eq. (5) on the lattice plus the contact particle's pressure"
    tol_reason: "the held state is two exact lattice circles; residual 1e-10 x force scale"
  - quantity: zeros.1.02.1
    value: X_up.1.02
    tol: 1.0e-6
    source: "the stable zero of v(X) at F = 1.02 x force scale (fixed-X root) is the state of the quasi-static sweep at F = 1.02 x force scale"
    tol_reason: "two independent computations; the sweep state is converged to 1e-10 x force scale, the root to 1e-12 in X"
  - quantity: zeros.1.05.1
    value: X_up.1.05
    tol: 1.0e-6
    source: "the stable zero of v(X) at F = 1.05 x force scale is the quasi-static sweep's state at F = 1.05 x force scale"
    tol_reason: "as above"
  - quantity: continuation.fold_F
    value: fold_F
    tol: 1.0e-6
    source: "independent methods: the fold of the pseudo-arclength continuation (KINSOL on the bordered system) equals the maximum of F(X) from the fixed-X scan"
    tol_reason: "both converge to ~1e-9 (fold located by Brent on the tangent / on F(X))"
  - quantity: continuation.X_at.1.02
    value: X_up.1.02
    tol: 1.0e-8
    source: "the continuation's stable branch equals the quasi-static sweep's state at F = 1.02 x force scale"
    tol_reason: "both polished to round-off (1e-10 x force scale plus one Newton step)"
  - quantity: continuation.X_at.1.05
    value: zeros.1.05.1
    tol: 1.0e-8
    source: "the continuation's stable branch equals the stable zero of v(X) at F = 1.05 x force scale (fixed-X root)"
    tol_reason: "as above"
  - quantity: continuation.release_F
    value: release_theory
    tol: 1.0e-8
    source: "the release found on the held segment of the continuation equals P (cot(2 pi/N) + 1)"
    tol_reason: "exact lattice circles"
  - quantity: continuation.X_unstable_at.1.05
    value: zeros.1.05.0
    tol: 1.0e-8
    source: "the continuation's unstable branch (beyond the fold) equals the paper's fixed-X construction: the unstable zero of v(X) at F = 1.05 x force scale (Fig. 3a)"
    tol_reason: "both polished to round-off"
