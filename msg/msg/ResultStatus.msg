# Whether one result of a parameter revision is valid. Every latched result carries its own
# (`status`), and ~/hopf_point carries the status of each of the others for its revision.

uint8 PENDING=0                 # being computed (not yet published for this revision)
uint8 VALID=1                   # computed: the message's numbers belong to this revision
uint8 FAILED=2                  # the computation failed for this revision: no numbers, reason says why

uint8 state                     # PENDING, VALID or FAILED
string reason                   # why it failed (empty unless FAILED)
