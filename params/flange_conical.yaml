# The default wheelset (the paper's section 5 with h3 = h1, p3 = 0: conical wheel) with a flange:
# lateral flange contact stiffness 1.46e7 N/m beyond a clearance of 9.1 mm, C2 smoothing 0.5 mm
# (issue 11). The Hopf point is supercritical: the nonlinear critical speed is V0.
hopf_wheelset:
  ros__parameters:
    p3: 0.0  # cubic wheel-profile coefficient (eq. 48) [s^-2]
    flange_stiffness: 14600000.0  # lateral flange contact stiffness [N/m]
    flange_clearance: 0.0091  # flangeway clearance at the centred position [m]
    flange_smoothing: 0.0005  # width of the C2 transition into full flange stiffness [m]
