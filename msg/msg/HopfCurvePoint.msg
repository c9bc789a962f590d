# One point of the Hopf curve of a stability chart: the Hopf point (onset of hunting) at one value
# of the chart's parameter. SI units (REP-103).

float64 parameter_value           # value of the chart's parameter (its own unit)
float64 critical_speed            # linear critical speed V0 (m/s)
float64 gamma0                    # reciprocal speed at the Hopf point, Gamma0 = f k/(m V0) (s^-1)
float64 period0                   # period of the linear oscillation at onset, T0 = 2 pi/beta (s)
float64 first_lyapunov            # first Lyapunov coefficient l1 (dimensionless; < 0 supercritical)
float64 criterion_64              # the paper's orbital-stability expression (64) (> 0: stable orbits)
bool sample                       # true: at one of the chart's sample values (a row of Chart.points); false: a continuation step between them
