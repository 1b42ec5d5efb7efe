name: fig3
title: "Fig. 3: the fixed-X condition (K'' = 0, P = 0.01): v(X) at F = 1.62, 1.67 and the subcritical branches X(F)"
model: {N: 1000, K: 64, P: 0.01}
panels:
  - id: fixed_x
    kind: fixed_x
    parameter: F
    curves: [1.62, 1.67]
    X_min: 0.005
    X_max: 3.0
    X_points: 60
  - id: sweep
    kind: sweep
    parameter: F
    start: 1.5
    stop: 1.75
    step: 0.005
    back_to: 1.55
  - id: continuation
    kind: continuation
    key: continuation
    parameter: F
    compare_at: [1.62, 1.67]
expect:
  - quantity: fold_F
    value: 1.685
    tol: 0.005
    source: "Sec. II: the one-cell state becomes unstable at F = 1.685 (Fig. 2b); Fig. 3b: the branches meet there"
    tol_reason: "one paper step (0.005); our fold is exact (Brent on the maximum of F(X), xatol 1e-8)"
  - quantity: fold_F
    value: upper_critical_F
    tol: 0.005
    source: "our own quasi-static sweep: the fold lies within one step above the last stable grid point"
    tol_reason: "one sweep step"
  - quantity: release_F
    value: release_theory
    tol: 1.0e-8
    source: "closed form P (cot(2 pi/N) + 1): Eq. (5) on the lattice plus the contact particle's pressure"
    tol_reason: "the held state is two exact lattice circles; residual 1e-10 x force scale"
  - quantity: zeros.1.62.1
    value: X_up.1.62
    tol: 1.0e-6
    source: "the stable zero of v(X) at F = 1.62 (fixed-X root) is the state of the quasi-static sweep at F = 1.62"
    tol_reason: "two independent computations; the sweep state is converged to 1e-10 x force scale, the root to 1e-12 in X"
  - quantity: zeros.1.67.1
    value: X_up.1.67
    tol: 1.0e-6
    source: "the stable zero of v(X) at F = 1.67 is the quasi-static sweep's state at F = 1.67"
    tol_reason: "as above"
  - quantity: continuation.fold_F
    value: fold_F
    tol: 1.0e-6
    source: "independent methods: the fold of the pseudo-arclength continuation (KINSOL on the bordered system) equals the maximum of F(X) from the fixed-X scan"
    tol_reason: "both converge to ~1e-9 (fold located by Brent on the tangent / on F(X))"
  - quantity: continuation.X_at.1.62
    value: X_up.1.62
    tol: 1.0e-8
    source: "the continuation's stable branch equals the quasi-static sweep's state at F = 1.62"
    tol_reason: "both polished to round-off (1e-10 x force scale plus one Newton step)"
  - quantity: continuation.X_at.1.67
    value: zeros.1.67.1
    tol: 1.0e-8
    source: "the continuation's stable branch equals the stable zero of v(X) at F = 1.67 (fixed-X root)"
    tol_reason: "as above"
  - quantity: continuation.release_F
    value: release_theory
    tol: 1.0e-8
    source: "the release found on the held segment of the continuation equals P (cot(2 pi/N) + 1)"
    tol_reason: "exact lattice circles"
  - quantity: continuation.X_unstable_at.1.67
    value: zeros.1.67.0
    tol: 1.0e-8
    source: "the continuation's unstable branch (beyond the fold) equals the paper's fixed-X construction: the unstable zero of v(X) at F = 1.67 (Fig. 3a)"
    tol_reason: "both polished to round-off"
