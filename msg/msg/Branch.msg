# One whole computation: the Hopf point and Weber's branch of periodic orbits from it.
# Same names as `hopf-wheelset branch --json`.

std_msgs/Header header          # stamp: when the computation finished
HopfPoint hopf                  # the Hopf point the branch starts from (with the parameter set)
BranchPoint[] points            # converged orbits, in increasing epsilon
bool stopped                    # true if Weber's iteration stopped converging before epsilon_max
float64 stop_epsilon            # epsilon of the failed attempt (NaN when not stopped)
string stop_reason              # why it stopped (empty when not stopped)
float64 compute_time            # wall-clock time of the computation (s)
ResultStatus status             # VALID, or FAILED for hopf.parameters_revision (then points is empty)
