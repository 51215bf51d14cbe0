# afntsm: the paper's gains (section 4.1) and the choices where it is silent (docs/paper.md).
# `/**` so that a later `-p name:=value` on the command line still wins.
/**:
  ros__parameters:
    variant: afntsm
    period: 0.001
    mbar: [0.15, 0.15]
    K: [0.9, 0.9]
    p: 5
    q: 3
    a: [200.0, 200.0]
    eta_gamma: [10.0, 10.0]
    eta_sigma: [200.0, 200.0]
    sigma0: [0.0, 0.0]
    sigma_max: [100.0, 100.0]
    gamma_max: [50.0, 50.0]
    fuzzy_centres: [-0.04, -0.02, 0.0, 0.02, 0.04]
    fuzzy_widths: [0.02, 0.02, 0.02, 0.02, 0.02]
    gamma0: [-10.0, -5.0, 0.0, 5.0, 10.0]
    l1_hat: 1.2
    l2_hat: 1.3
    velocity_source: "difference"
    tau_init: [0.0, 0.0]
