"""The three control laws by name (the controller's `variant`) and the space each works in.

  joint_ntsm  controller 1, eq 46: joint space, K_sw sat(s, Phi)
  task_ntsm   controller 2, eq 15 with sat (eq 47): task space, K_sw sat(s, Phi)
  afntsm      controller 3, eq 22: task space, adaptive fuzzy k + rho s (eqs 24-34)

A plain table with no compiled code behind it, so that the tools that only read results (tde-score,
the figures) can name a variant's space and units without importing the laws.
"""

VARIANTS = ("joint_ntsm", "task_ntsm", "afntsm")

# the space of the law's errors and of its switching term: the term adds to the joint
# acceleration command (eq 46) or to the task acceleration command (eqs 15, 22)
SPACE = {"joint_ntsm": "joint", "task_ntsm": "task", "afntsm": "task"}
FUZZY = ("afntsm",)

# per space: the names of the two axes and the switching term's unit
AXES = {"joint": ("joint 1", "joint 2"), "task": ("x", "y")}
SWITCHING_UNIT = {"joint": "rad/s^2", "task": "m/s^2"}
