name: bilayer_twist
title: "Bilayer: necking by twist (K' = K) with bending. Fold and release angles versus kappa_eff / (T R^2); the single chain with the equivalent bending term"
# N = 1000, K = K' = 32 per leaflet (2K = 2K' = 64 per site: the paper's K' = K of Figs. 6, 7), P = 0.01,
# K_h = K, twist (Eq. 8 on both leaflets, both leaflets clamped, Eq. 7).  kappa_eff / (T R^2) = (h / 2R)^2.
model: {kind: bilayer, N: 1000, K: 32, P: 0.01, K_prime: 32, K_h: 32, h: 0.197894, twist: true}
units: absolute   # the values below are in the model's own units
panels:
  - id: necking
    kind: critical_vs
    parameter: h
    driven: phi0
    values: [0.079157, 0.197894, 0.395787, 0.554102, 0.791574, 1.108204, 1.583149]
    refine_closing: true
  - id: continuation
    key: continuation
    kind: continuation
    parameter: phi0
    ds_max: 0.1
  - id: chain
    key: chain
    kind: critical_vs
    model: {kind: twist, K: 64, K_prime: 64}
    parameter: kappa
    driven: phi0
    values: [0.0, 0.0024930989018939137, 0.015582104354892587, 0.062328102461367066, 0.12216316901248088,
             0.24931240984546826]
    refine_closing: true
expect:
  - quantity: continuation.fold_phi0
    value: critical_vs_h.1.upper
    tol: 1.0e-8
    source: "independent methods at h = 0.05 R: the continuation's fold and the maximum of phi0*(X) of the fixed-X scan"
    tol_reason: "both converge to ~1e-12 (measured 2e-13)"
  - quantity: continuation.release_phi0
    value: critical_vs_h.1.lower
    tol: 1.0e-8
    source: "independent methods at h = 0.05 R: the continuation's release event and v(0, phi0) = 0"
    tol_reason: "both polished to round-off"
  - quantity: critical_vs_h.6.upper
    value: critical_vs_h.0.upper
    relation: less
    tol: 0.2
    source: "bending lowers the necking angle: 2.049 at kappa_eff/(T R^2) = 1e-4, 1.792 at 0.04 (the single chain without bending: 2.061)"
    tol_reason: "a sign with a margin of 0.2 rad"
  - quantity: critical_vs_h.6.width
    value: critical_vs_h.0.width
    relation: less
    tol: 0.2
    source: "bending narrows the hysteresis of the twist (0.408 -> 0.081) without closing it up to kappa_eff/(T R^2) = 0.04 (cusp_kappa null)"
    tol_reason: "a sign with a margin"
  - quantity: chain.critical_vs_kappa.5.lower
    value: chain.critical_vs_kappa.0.lower
    tol: 0.002
    source: "the single chain's release angle barely moves with bending (1.5738 -> 1.5748): the held state is the untwisted held cells rotated rigidly, and the bending energy is invariant under that rotation"
    tol_reason: "the cells themselves change a little with bending (measured +0.001)"
  - quantity: chain.critical_vs_kappa.2.upper
    value: critical_vs_h.1.upper
    relation: less
    tol: 0.02
    source: "the equivalent chain (kappa = kappa_eff at h = 0.05 R) necks at a lower angle than the bilayer (1.996 against 2.035)"
    tol_reason: "a sign: the two ways of adding bending differ by 2 % here"
