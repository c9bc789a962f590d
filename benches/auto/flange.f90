!---------------------------------------------------------------------------------------------
! The wheelset of Huilgol, Janus, Lohe & Sag (1984), eq. (49), with the flange force of issue 11
! (src/flange.rs), for AUTO-07p: the comparison in benches/README.md, run by benches/auto/run.sh.
! State U = (z, z', theta, theta'); PAR(1) = forward speed V (m/s), PAR(2) = p3 (s^-2),
! PAR(3) = flange stiffness (N/m), PAR(4) = clearance (m), PAR(5) = smoothing (m),
! PAR(11) = period (s). The other values are the paper's section 5 (params/hopf_wheelset.yaml).
!---------------------------------------------------------------------------------------------
SUBROUTINE FUNC(NDIM,U,ICP,PAR,IJAC,F,DFDU,DFDP)
  IMPLICIT NONE
  INTEGER, INTENT(IN) :: NDIM, ICP(*), IJAC
  DOUBLE PRECISION, INTENT(IN) :: U(NDIM), PAR(*)
  DOUBLE PRECISION, INTENT(OUT) :: F(NDIM)
  DOUBLE PRECISION, INTENT(INOUT) :: DFDU(NDIM,NDIM), DFDP(NDIM,*)
  DOUBLE PRECISION, PARAMETER :: A = 41400D0, H1 = 10.35D0, H3 = 10.35D0, P1 = 3219D0
  DOUBLE PRECISION, PARAMETER :: RHO = 0.00225D0, SIG = 1D0, KC = 2D0, M = 907D0
  DOUBLE PRECISION, PARAMETER :: FC = 13.35D6, B = 0.7112D0
  DOUBLE PRECISION G, Z, S, UU, PHI, K, D, W
  G = FC*KC/(M*PAR(1))
  K = PAR(3)/M
  D = PAR(4)/B
  W = PAR(5)/B
  Z = U(1)
  S = SIGN(1D0, Z)
  UU = ABS(Z) - D
  IF (K == 0D0 .OR. UU <= 0D0) THEN
    PHI = 0D0
  ELSE IF (UU < W) THEN
    PHI = K*S*(UU**3/W**2 - UU**4/(2D0*W**3))
  ELSE
    PHI = K*S*(UU - W/2D0)
  END IF
  F(1) = U(2)
  F(2) = -H1*Z - H3*Z**3 - G*U(2) + A*U(3) - RHO*G*U(4) - PHI
  F(3) = U(4)
  F(4) = -P1*Z - PAR(2)*Z**3 + SIG*RHO*G*U(2) - A*SIG*RHO*U(3) - G*SIG*U(4)
END SUBROUTINE FUNC

SUBROUTINE STPNT(NDIM,U,PAR,T)
  IMPLICIT NONE
  INTEGER, INTENT(IN) :: NDIM
  DOUBLE PRECISION, INTENT(INOUT) :: U(NDIM), PAR(*)
  DOUBLE PRECISION, INTENT(IN) :: T
  U = 0D0
  PAR(1) = 2.5D0
  PAR(2) = 2.0D6
  PAR(3) = 1.46D7
  PAR(4) = 0.0091D0
  PAR(5) = 0.0005D0
END SUBROUTINE STPNT

SUBROUTINE BCND
END SUBROUTINE BCND

SUBROUTINE ICND
END SUBROUTINE ICND

SUBROUTINE FOPT
END SUBROUTINE FOPT

SUBROUTINE PVLS
END SUBROUTINE PVLS
