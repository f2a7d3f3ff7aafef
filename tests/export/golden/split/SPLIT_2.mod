MODULE SPLIT_2
  ! planner: 5 moves over 0.040 s for abb_irb120 (IRC5), joints in degrees; 2023-11-14T22:13:20Z (part 2/3)
  CONST jointtarget jt3 := [[12.0321,-5.6837,16.7304,3.4357,-39.8779,57.2270],[9E+09,9E+09,9E+09,9E+09,9E+09,9E+09]];
  CONST jointtarget jt4 := [[12.3186,-5.6264,16.5012,5.1497,-39.7633,57.1411],[9E+09,9E+09,9E+09,9E+09,9E+09,9E+09]];
  PROC SPLIT_run2()
    MoveAbsJ jt3, v1000\T:=0.010, z7, tool0;
    MoveAbsJ jt4, v1000\T:=0.010, z7, tool0;
  ENDPROC
ENDMODULE
