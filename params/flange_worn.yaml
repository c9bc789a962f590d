# The default wheelset with a worn profile: a rolling-radius difference that steepens towards the
# flange (p3 = 2.0e6 s^-2, far above the bound (76) p3 < 311 h3 = 3219 s^-2: subcritical Hopf
# point), and the flange of params/flange_conical.yaml (issue 11). Bistable between the fold of
# the periodic branch (the nonlinear critical speed) and V0.
hopf_wheelset:
  ros__parameters:
    p3: 2000000.0  # cubic wheel-profile coefficient (eq. 48) [s^-2]
    flange_stiffness: 14600000.0  # lateral flange contact stiffness [N/m]
    flange_clearance: 0.0091  # flangeway clearance at the centred position [m]
    flange_smoothing: 0.0005  # width of the C2 transition into full flange stiffness [m]
