# A generalised Hopf (Bautin) point of a stability chart: where the first Lyapunov coefficient
# vanishes and the Hopf point turns from supercritical to subcritical; the fold curve starts there.

float64 parameter_value           # value of the chart's parameter there (its own unit)
float64 critical_speed            # V0 there (m/s)
float64 second_lyapunov           # second Lyapunov coefficient l2 (dimensionless); NaN: not computed
