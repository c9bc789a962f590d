# A stability chart of the wheelset (issue 12): the linear (Hopf) and nonlinear (fold of cycles)
# critical speeds against one model parameter, with the Bautin points. What
# ~/compute_stability_chart returns as its result (the result has exactly these fields) and what
# ~/stability_chart latches. SI units (REP-103); parameter values in the parameter's own unit.

std_msgs/Header header             # stamp: when the chart was finished (or cancelled)
string parameter                   # the parameter varied (as the goal named it)
float64 from_value                 # range start (the parameter's own unit)
float64 to_value                   # range end (the parameter's own unit)
bool log_spacing                   # whether the chart points were log spaced
uint32 parameters_revision         # the node's parameter revision the chart was computed from
uint64 parameters_hash             # hash of that parameter set (as HopfPoint.parameters_hash)
HopfCurvePoint[] hopf_curve        # the Hopf curve: every accepted continuation point, in order of the parameter
string hopf_curve_end              # why it ended: range_end | cancelled | invalid at VALUE: why | lost at VALUE: why | point_cap at VALUE: N points
FoldCurvePoint[] fold_curve        # the fold-of-cycles curve: every accepted continuation point, in order along the curve
BautinPoint[] bautin_points        # generalised Hopf points located on the Hopf curve
string[] fold_curve_ends           # where and why the fold curve ends (ended: ..., one per direction: bautin, range end, grazing the flange, ...), or why it is missing (not_computed | no_subcritical_sample | no_fold | failed | cancelled: ...)
ChartPoint[] points                # the chart sampled at the goal's `points` parameter values
bool complete                      # false: cancelled or failed part way, the curves are what was computed
string status_text                 # what happened (done, cancelled after N of M, or why it failed)
float64 compute_time               # wall-clock time of the computation (s)
