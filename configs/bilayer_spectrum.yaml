name: bilayer_spectrum
title: "Bilayer: the circle's shape modes q = 2..20, static stiffness and relaxation rates against the ring with tension and bending; kappa_eff"
# The study's reference bilayer: N = 1000, K = 32 per leaflet (2K = 64 per site, the paper's K), P = 0.01,
# h = 0.05 R (R = 3.95787 the mid radius, = the paper's circle), K_h = K.  kappa_eff = K a h^2 / 2 = 0.0155821.
model: {kind: bilayer, N: 1000, K: 32, P: 0.01, K_h: 32, h: 0.197894}
units: absolute   # the values below are in the model's own units
panels:
  - id: bilayer
    kind: mode_spectrum
    q_min: 2
    q_max: 20
    fit_q_min: 8
  - id: rigid
    key: rigid
    kind: mode_spectrum
    model: {K_h: 3200}
  - id: slip
    key: slip
    kind: mode_spectrum
    model: {K_h: 2}
  - id: chain
    key: chain
    kind: mode_spectrum
    # the single chain with the equivalent bending term: 2K per site, kappa = the bilayer's kappa_eff
    model: {kind: planar, K: 64, kappa: 0.015582104354892585}
expect:
  - quantity: kappa_eff_relative_error
    value: 0
    tol: 0.02
    source: "docs/bilayer.md section 3: kappa_eff = K a h^2 / 2 (two leaflets of stretch modulus K a at +/- h/2), slip-softened kappa(k) = kappa / (1 + K d0^2 k^2 / (4 K_h))"
    tol_reason: "the ring's correction to the flat-ladder formula is O(1/q^2), ~1/q_min^2 = 1.6 % at q_min = 8 (measured -1.3 %; it falls 4x with q_min = 16: -0.35 %)"
  - quantity: rigid.kappa_eff_relative_error
    value: 0
    tol: 0.02
    source: "as above, K_h = 100 K (no slip)"
    tol_reason: "as above (measured -0.8 %)"
  - quantity: slip.kappa_eff_relative_error
    value: 0
    tol: 0.02
    source: "as above, K_h = K / 16: the slip dominates at q >~ R / lambda = 10 (lambda^2 = K d0^2 / (4 K_h))"
    tol_reason: "as above (measured -1.3 %); without the slip correction the fit would be off by a factor ~2"
  - quantity: chain.kappa_eff_relative_error
    value: 0
    tol: 1.0e-9
    source: "the single chain's bending term: its exact 2 x 2 mode matrix (bending.ring_mode_matrix)"
    tol_reason: "exact lattice theory: round-off"
  - quantity: rigid.rate_shift_at_q_max
    value: 0.01
    relation: less
    tol: 0
    source: "docs/bilayer.md section 3: the free relaxation rates do not show the bilayer's bending (isotropic zero-rest-length leaflets)"
    tol_reason: "measured 0.5 % at q = 20, where bending adds 25 % to the static stiffness (rigid.static_shift_at_q_max)"
  - quantity: rigid.static_shift_at_q_max
    value: 0.2
    relation: greater
    tol: 0
    source: "the static stiffness does show it"
    tol_reason: "a sign: bending is a quarter of the stiffness at q = 20"
  - quantity: chain.rate_shift_at_q_max
    value: 0.15
    relation: greater
    tol: 0
    source: "the single chain's bending term shows in the rates (+22 % at q = 20) as in the static stiffness (+25 %)"
    tol_reason: "a sign"
