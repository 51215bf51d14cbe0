# joint_ntsm: the paper's gains (section 4.1) and the choices where it is silent (docs/paper.md).
# `/**` so that a later `-p name:=value` on the command line still wins.
/**:
  ros__parameters:
    variant: joint_ntsm
    period: 0.001
    mbar: [0.15, 0.15]
    K: [0.9, 0.9]
    p: 5
    q: 3
    k_sw: [10.0, 10.0]
    phi: [0.04, 0.04]
    l1_hat: 1.2
    l2_hat: 1.3
    elbow: "up"
    tau_init: [0.0, 0.0]
