MODULE SPLIT_3
  ! planner: 5 moves over 0.040 s for abb_irb120 (IRC5), joints in degrees; 2023-11-14T22:13:20Z (part 3/3)
  CONST jointtarget jt5 := [[12.6051,-5.5462,16.2720,6.8590,-39.6487,57.0208],[9E+09,9E+09,9E+09,9E+09,9E+09,9E+09]];
  PROC SPLIT_run3()
    MoveAbsJ jt5, v1000\T:=0.010, fine, tool0;
  ENDPROC
ENDMODULE
