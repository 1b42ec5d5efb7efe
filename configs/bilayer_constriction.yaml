name: bilayer_constriction
title: "Bilayer: ring constriction with bending. Fold and release F versus kappa_eff / (T R^2), the cusp, the thin limit, the single chain with the equivalent bending term, profiles"
# N = 1000, K = 32 per leaflet (2K = 64 per site: the paper's K), P = 0.01: the mid radius R = 3.95787 is the
# paper's circle.  K_h = K.  Reference thickness h = 0.05 R (kappa_eff = K a h^2 / 2 = 0.0155821, a = 2 R sin(pi/N)).
# kappa_eff / (T R^2) = (h / 2R)^2 with T = 2 K a the membrane tension: the values of h below span
# kappa_eff / (T R^2) = 1e-4 .. 0.04.
model: {kind: bilayer, N: 1000, K: 32, P: 0.01, K_h: 32, h: 0.197894}
units: absolute   # the values below are in the model's own units
panels:
  - id: exact
    kind: fixed_x
    parameter: F
    X_points: 40
  - id: continuation
    key: continuation
    kind: continuation
    parameter: F
  - id: cusp
    kind: critical_vs
    parameter: h
    driven: F
    values: [0.079157, 0.118736, 0.197894, 0.277051, 0.395787, 0.554102, 0.791574, 1.108204, 1.583149]
    refine_closing: true
  - id: kprime
    key: kprime
    kind: critical_vs
    model: {K_prime: 32}
    parameter: h
    driven: F
    values: [0.079157, 0.118736, 0.197894, 0.277051, 0.395787, 0.554102, 0.791574, 1.108204, 1.583149]
    refine_closing: true
  - id: chain
    key: chain
    kind: critical_vs
    # the single chain with the equivalent bending term: 2K per site, kappa = kappa_eff of the h values above
    # (up to kappa_eff / (T R^2) = 0.01: beyond, the 4th difference's round-off exceeds the Newton tolerance)
    model: {kind: planar, K: 64}
    parameter: kappa
    driven: F
    values: [0.0, 0.0024930989018939137, 0.0056095197727928535, 0.015582104354892587, 0.03054079225312022,
             0.062328102461367066, 0.12216316901248088, 0.24931240984546826]
    refine_closing: true
  - id: chain_kprime
    key: chain_kprime
    kind: critical_vs
    model: {kind: planar, K: 64, K_prime: 64}
    parameter: kappa
    driven: F
    values: [0.0, 0.0024930989018939137, 0.0056095197727928535, 0.015582104354892587, 0.03054079225312022,
             0.062328102461367066, 0.12216316901248088, 0.24931240984546826]
    refine_closing: true
  # The thin limit h -> 0 (h / R = 0.0125 .. 0.1, h = 2 a .. 16 a) at K_h = K / 4, by continuation: at this soft
  # coupling the fixed-X scan's root in F per X can land on a coexisting state (h = 0.025 R: 1.7027 at
  # X = 0.51 beside the continued branch's fold 1.6997 at X = 0.37); at K_h = K both methods agree to 1e-12.
  - id: thin_0125
    key: thin_0125
    kind: continuation
    model: {K_h: 8, h: 0.049473}
    parameter: F
  - id: thin_025
    key: thin_025
    kind: continuation
    model: {K_h: 8, h: 0.098947}
    parameter: F
  - id: thin_05
    key: thin_05
    kind: continuation
    model: {K_h: 8, h: 0.197894}
    parameter: F
  - id: thin_1
    key: thin_1
    kind: continuation
    model: {K_h: 8, h: 0.395787}
    parameter: F
  - id: profiles
    key: profiles
    kind: profiles
    parameter: F
    values: [0.0, 1.6, 1.7, 1.75]
  - id: profiles_chain
    key: profiles_chain
    kind: profiles
    model: {kind: planar, K: 64, kappa: 0.015582104354892587}
    parameter: F
    values: [0.0, 1.6, 1.7, 1.75]
  - id: profiles_thick
    key: profiles_thick
    kind: profiles
    # h = 0.28 R, beyond the cusp: the neck closes continuously (supercritical)
    model: {h: 1.108204}
    parameter: F
    values: [0.0, 1.8, 2.0, 2.05, 2.1]
expect:
  - quantity: kappa_eff
    value: 0.0155821
    tol: 1.0e-7
    source: "docs/bilayer.md section 3: kappa_eff = K a h^2 / 2 = 32 x 0.0248680 x 0.197894^2 / 2"
    tol_reason: "six digits"
  - quantity: kappa_eff_over_TR2
    value: 0.000625
    tol: 1.0e-8
    source: "kappa_eff / (T R^2) = (h / 2R)^2 with T = 2 K a: h = 0.05 R"
    tol_reason: "h rounded to six digits"
  - quantity: fold_F
    value: continuation.fold_F
    tol: 1.0e-8
    source: "independent methods: the fold of the fixed-X branch (max of F*(X), Brent) and of the pseudo-arclength continuation"
    tol_reason: "both converge to ~1e-12; the fixed-X root in F per X (the bilayer's F acts on the unpinned outer pair)"
  - quantity: release_F
    value: continuation.release_F
    tol: 1.0e-8
    source: "independent methods: v(0, F) = 0 of the fixed-X condition and the release event of the continuation"
    tol_reason: "both polished to round-off (they agree to 4e-13)"
  - quantity: fold_F
    value: 1.6891858
    relation: greater
    tol: 0.02
    source: "bending makes the splitting harder: the single chain (2K, no bending) folds at 1.6891858"
    tol_reason: "more than the thin limit's other corrections (thin_0125: 1.4e-4 at h = 2a)"
  - quantity: hysteresis_width
    value: chain.critical_vs_kappa.0.width
    relation: less
    tol: 0.02
    source: "bending narrows the hysteresis: 0.0564 against the chain's 0.0877 without bending"
    tol_reason: "a sign with margin"
  - quantity: cusp_kappa_over_TR2
    value: 0.0049
    relation: greater
    tol: 0
    source: "the hysteresis closes (the contact slope dF*/dX at X = 0 changes sign; Brent on it) between the grid's last subcritical and first supercritical rows"
    tol_reason: "the bracket of the grid (critical_vs_h rows 5 and 6); the located cusp is 0.0086 (h = 0.185 R)"
  - quantity: cusp_kappa_over_TR2
    value: 0.01
    relation: less
    tol: 0
    source: "as above"
    tol_reason: "the bracket's upper end"
  - quantity: kprime.cusp_kappa_over_TR2
    value: 0.00122
    relation: greater
    tol: 0
    source: "at K' = K the hysteresis closes at a smaller bending (0.0021, h = 0.091 R): between rows 3 and 4"
    tol_reason: "the grid's bracket"
  - quantity: kprime.cusp_kappa_over_TR2
    value: 0.0025
    relation: less
    tol: 0
    source: "as above"
    tol_reason: "the bracket's upper end"
  - quantity: thin_0125.fold_F
    value: 1.6891858
    tol: 0.001
    source: "thin limit: h = 0.0125 R (2 a), K_h = K/4: the single chain with 2K (N = 1000, K = 64, P = 0.01) folds at 1.6891858"
    tol_reason: "measured -1.4e-4; below h ~ 2 a the rungs at the forced site compress by ~a and the lattice takes over"
  - quantity: thin_0125.release_F
    value: 1.6139
    tol: 0.004
    source: "thin limit of the release: the chain's 1.6015285 plus the thickness's contact offset s h/2 (the inner leaflets touch when the mid-surface is at X = h/2; s = 0.502 the chain's dF*/dX at X = 0, h/2 = 0.0247)"
    tol_reason: "measured 1.6111: the offset is first order in h, its O(h^2) and the diagonals' bond stiffening (K_h a^2/d0^2) remain"
  - quantity: chain.critical_vs_kappa.3.upper
    value: critical_vs_h.2.upper
    tol: 0.02
    source: "the single chain with kappa = kappa_eff (h = 0.05 R): fold 1.72780 against the bilayer's 1.73804"
    tol_reason: "predicted difference of order 1 %: the diagonals stiffen the bonds by K_h a^2/(K d0^2) = 1.5 %, and the bilayer's kappa scales as the stretch a/a0 while the chain's fixed-a0 term scales as (a/a0)^3 (bonds 0.23-0.56 a0 at the fold); measured 0.6 %"
  - quantity: chain.critical_vs_kappa.3.width
    value: hysteresis_width
    relation: greater
    tol: 0.05
    source: "the two ways of adding bending disagree on the hysteresis: the chain's release stays at 1.58 (its bending vanishes like (a/a0)^3 in the shrunk held cells), so its hysteresis widens (0.146) while the bilayer's narrows (0.056)"
    tol_reason: "a sign with a margin of 0.05"
