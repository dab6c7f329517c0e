"""Constants shared by the compiled kernels: fast-math flags, energy slots, loop status codes."""

#: fast arithmetic without assuming finite values (blow-up detection must still see NaN and inf)
FAST = {"contract", "arcp", "nsz", "reassoc"}

#: slots of the energy rows [J]; E_DISSIPATED accumulates the work of the twist damping
E_KIN_TRANS, E_KIN_ROT, E_STRETCH, E_BEND, E_TWIST, E_DISSIPATED = 0, 1, 2, 3, 4, 5
N_ENERGY = 6

#: what a call of the time loop returns as its status
STATUS_OK, STATUS_NONFINITE, STATUS_BLOWUP, STATUS_STOPPED, STATUS_OPENED = 0, 1, 2, 3, 4
#: an edge stretched or compressed by more than this means the run blew up
MAX_STRAIN = 0.5
