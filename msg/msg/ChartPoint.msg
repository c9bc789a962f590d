# One row of a stability chart: the critical speeds at one value of the chart's parameter.
# SI units (REP-103); the parameter value is in the parameter's own unit (`hopf-wheelset params`).

float64 parameter_value           # value of the chart's parameter there (its own unit)
float64 linear_critical_speed     # V0, the Hopf point: the straight run loses stability above it (m/s)
float64 nonlinear_critical_speed  # lowest speed with a stable hunting orbit: V0 when supercritical, the fold of cycles below V0 when subcritical with a fold (bistable between it and V0) (m/s); NaN: not known
float64 first_lyapunov            # l1 at the Hopf point (dimensionless; < 0 supercritical, > 0 subcritical)
string regime                     # supercritical | subcritical_with_fold | subcritical | degenerate (l1 = 0, a Bautin point)
