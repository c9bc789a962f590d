# One row of a stability chart: the critical speeds at one value of the chart's parameter.
# SI units (REP-103); the parameter value is in the parameter's own unit (`hopf-wheelset params`).

float64 parameter_value           # value of the chart's parameter there (its own unit)
float64 linear_critical_speed     # V0, the Hopf point: the straight run loses stability above it (m/s)
float64 nonlinear_critical_speed  # lowest speed with a stable hunting orbit: V0 when supercritical, the fold of cycles below V0 when subcritical with a fold (bistable between it and V0) (m/s); NaN: not known
float64 first_lyapunov            # l1 at the Hopf point (dimensionless; < 0 supercritical, > 0 subcritical)
string regime                     # supercritical | subcritical_with_fold | subcritical | degenerate (l1 = 0, a Bautin point)
bool has_fold                     # whether the chart's fold-of-cycles curve crosses this value (the fold_* fields hold it)
float64 fold_speed_mps            # speed of that fold of cycles (m/s); below V0 it is the nonlinear critical speed; NaN: no fold
float64 fold_period_s             # period of the orbit at the fold (s); NaN: no fold
float64 fold_lateral_amplitude_m  # its max|y| (m); NaN: no fold
float64 fold_yaw_amplitude_rad    # its max|theta| (rad); NaN: no fold
float64 fold_flange_penetration_m # its max(max|y| - flange clearance, 0) (m); NaN: no fold
Complex[4] fold_multipliers       # its four Floquet multipliers (dimensionless), the trivial one first; zeros: no fold
float64 bistable_from_mps         # bistable speed range: the stable straight run and a stable hunting orbit coexist from here (m/s); NaN: none
float64 bistable_to_mps           # ... up to here (V0) (m/s); NaN: none
float64 fold_speed_error_mps      # error estimate of fold_speed_mps (m/s): the fold solved again on its mesh refined x2 and x4, extrapolated (fold_speed_mps and fold_period_s are then the extrapolated values, to the digits their errors support); NaN: no fold or not estimated
float64 fold_period_error_s       # error estimate of fold_period_s (s); NaN: no fold or not estimated
