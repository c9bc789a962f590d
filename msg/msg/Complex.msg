# A complex number re + i im: an eigenvalue (1/s) or a Floquet multiplier (dimensionless).
float64 re
float64 im
