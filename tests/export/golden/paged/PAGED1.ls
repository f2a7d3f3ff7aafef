/PROG  PAGED1
/ATTR
OWNER		= MNEDITOR;
COMMENT		= "planner";
CREATE		= DATE 23-11-14  TIME 22:13:20;
MODIFIED	= DATE 23-11-14  TIME 22:13:20;
LINE_COUNT	= 2;
PROTECT		= READ_WRITE;
TCD:  STACK_SIZE	= 0,
      TASK_PRIORITY	= 50,
      TIME_SLICE	= 0,
      BUSY_LAMP_OFF	= 0,
      ABORT_REQUEST	= 0,
      PAUSE_REQUEST	= 0;
DEFAULT_GROUP	= 1,*,*,*,*;
CONTROL_CODE	= 00000000 00000000;
/MN
   1:J P[1] 10% FINE ;
   2:J P[2] 10msec CNT100 ;
/POS
P[1]{
   GP1:
	UF : 0, UT : 1,
	J1=    11.459 deg,	J2=    -5.730 deg,	J3=    22.918 deg,
	J4=     0.000 deg,	J5=   -40.107 deg,	J6=    57.296 deg
};
P[2]{
   GP1:
	UF : 0, UT : 1,
	J1=    11.746 deg,	J2=    -5.718 deg,	J3=    22.678 deg,
	J4=     1.719 deg,	J5=   -39.992 deg,	J6=    57.279 deg
};
/END
