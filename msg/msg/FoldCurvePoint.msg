# One point of the fold-of-cycles curve of a stability chart: the fold of the branch of periodic
# orbits (the nonlinear critical speed) at one value of the chart's parameter. SI units (REP-103).

float64 parameter_value           # value of the chart's parameter (its own unit)
float64 fold_speed                # forward speed of the fold (m/s)
float64 period                    # period of the orbit at the fold (s)
float64 lateral_amplitude         # max|z| of that orbit (dimensionless, z = y/b)
float64 lateral_amplitude_m       # max|y| = b max|z| (m)
float64 yaw_amplitude             # max|theta| (rad)
float64 flange_penetration_m      # max(max|y| - flange clearance, 0) of that orbit (m); 0 without a flange
Complex[4] multipliers            # its four Floquet multipliers (dimensionless), the trivial one (= 1) first; two are about 1 at a fold
float64 fold_speed_error          # error estimate of fold_speed (m/s), at the chart's samples (the fold solved again on its mesh refined x2 and x4); NaN: a point of the curve between samples, on its branch mesh (to about 1e-5 relative)
float64 period_error              # error estimate of period (s); NaN: not estimated
