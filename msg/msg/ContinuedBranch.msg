# The branch of periodic orbits continued past Weber's range, with Floquet multipliers, folds
# and other bifurcations: what ~/get_orbit answers from. Same names as
# `hopf-wheelset branch --method continuation --json`.

std_msgs/Header header          # stamp: when the computation finished
HopfPoint hopf                  # the Hopf point (with the parameter set, see HopfPoint)
ContinuationPoint[] points      # the orbits, in order along the branch
SpecialPoint[] special_points   # folds and multiplier crossings
string end                      # why it ended: max_speed_ratio | max_lateral_amplitude | max_points | step_too_small
string end_detail               # for step_too_small: what failed (empty otherwise)
uint32 steps_tried              # predictor-corrector steps tried (accepted and rejected)
uint32 newton_iterations        # Newton iterations in all
float64 compute_time            # wall-clock time of the continuation (s)
ResultStatus status             # VALID, or FAILED for hopf.parameters_revision (then points and special_points are empty)
