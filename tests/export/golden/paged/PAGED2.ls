/PROG  PAGED2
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
   1:J P[1] 10msec CNT100 ;
   2:J P[2] 10msec CNT100 ;
/POS
P[1]{
   GP1:
	UF : 0, UT : 1,
	J1=    12.032 deg,	J2=    -5.684 deg,	J3=    22.414 deg,
	J4=     3.436 deg,	J5=   -39.878 deg,	J6=    57.227 deg
};
P[2]{
   GP1:
	UF : 0, UT : 1,
	J1=    12.319 deg,	J2=    -5.626 deg,	J3=    22.128 deg,
	J4=     5.150 deg,	J5=   -39.763 deg,	J6=    57.141 deg
};
/END
